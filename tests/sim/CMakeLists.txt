# Simulator tests (GoogleTest, label sim) and the plant benchmark (label bench).
find_package(GTest REQUIRED)
find_package(tomlplusplus 3.3 REQUIRED)  # test_fsw_table reads the printed table back
include(GoogleTest)

add_executable(adcs_sim_tests
  test_math.cpp
  test_dynamics.cpp
  test_environment.cpp
  test_sensors.cpp
  test_scenario.cpp
  test_scenario_echo.cpp
  test_fsw_table.cpp
  test_simulation.cpp)
target_link_libraries(adcs_sim_tests PRIVATE adcs_sim tomlplusplus::tomlplusplus GTest::gtest_main adcs_host_warnings)
target_compile_definitions(adcs_sim_tests PRIVATE
  ADCS_SIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  ADCS_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/scenarios"
  ADCS_DOCS_DIR="${CMAKE_SOURCE_DIR}/docs"
  ADCS_OPENLOOP_EXE="$<TARGET_FILE:adcs_sim_openloop>")
add_dependencies(adcs_sim_tests adcs_sim_openloop)
if(TARGET adcs_sim_node_f64)  # --print-fsw-table
  target_compile_definitions(adcs_sim_tests PRIVATE ADCS_SIM_NODE_EXE="$<TARGET_FILE:adcs_sim_node_f64>")
  add_dependencies(adcs_sim_tests adcs_sim_node_f64)
endif()
gtest_discover_tests(adcs_sim_tests
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  PROPERTIES LABELS sim
  DISCOVERY_TIMEOUT 30)

add_test(NAME sim_bench_plant
  COMMAND adcs_bench_sim ${CMAKE_SOURCE_DIR}/scenarios/uys1_bench_env.toml)
set_tests_properties(sim_bench_plant PROPERTIES LABELS bench)
