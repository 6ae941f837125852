# Plant simulator (C++17, Eigen, toml++): models, scenario loader (which resolves the FSW table: adcs_table_meta),
# open-loop driver and benchmark.
# The closed-loop sim node (app/sim_node.cpp, one per flight-core variant) is built by app/node.cmake.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus 3.3 REQUIRED)

add_library(adcs_sim STATIC
  src/math.cpp
  src/environment.cpp
  src/plant.cpp
  src/sensors.cpp
  src/scenario_toml.cpp
  src/fsw_table.cpp
  src/scenario.cpp
  src/scenario_echo.cpp
  src/simulation.cpp
  src/io.cpp)
target_include_directories(adcs_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(adcs_sim PUBLIC cxx_std_17)
target_link_libraries(adcs_sim PUBLIC Eigen3::Eigen adcs_table_meta PRIVATE tomlplusplus::tomlplusplus adcs_host_warnings)

add_executable(adcs_sim_openloop app/openloop_main.cpp)
target_link_libraries(adcs_sim_openloop PRIVATE adcs_sim adcs_host_warnings)

add_executable(adcs_bench_sim app/bench_main.cpp)
target_link_libraries(adcs_bench_sim PRIVATE adcs_sim adcs_host_warnings)
# Bare LCM ping-pong with the lockstep link's message sizes: the transport's limit (tools/bench_loop).
add_executable(adcs_bench_pingpong app/bench_pingpong.c)
target_link_libraries(adcs_bench_pingpong PRIVATE adcs_lcmtypes_c adcs_host_warnings)
include(app/node.cmake)
