# The FSW parameter table (docs/tables.md): registry in fsw/inc/adcs/adcs_table_fields.h.
#   adcs_table       image check, CRC-32, UYS-1 default image: variant independent, no strings (flight side too)
add_library(adcs_table STATIC adcs_table_image.c adcs_cfg_uys1_image.c)
target_include_directories(adcs_table PUBLIC ${CMAKE_SOURCE_DIR}/fsw/inc)
target_compile_options(adcs_table PRIVATE -ffp-contract=off)
target_link_libraries(adcs_table PRIVATE adcs_fsw_warnings PUBLIC m)
set_target_properties(adcs_table PROPERTIES POSITION_INDEPENDENT_CODE ON)
#   adcs_table_meta  names, units, scenario keys, messages, TOML writer (host only: apps, sim, tools)
add_library(adcs_table_meta STATIC adcs_table_meta.c)
target_include_directories(adcs_table_meta PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(adcs_table_meta PUBLIC adcs_table PRIVATE adcs_host_warnings)
set_target_properties(adcs_table_meta PROPERTIES POSITION_INDEPENDENT_CODE ON)
#   adcs_table_tool  generates lcmtypes/fsw_table_t.lcm and docs/table-reference.md from the registry
add_executable(adcs_table_tool adcs_table_tool.c)
target_link_libraries(adcs_table_tool PRIVATE adcs_table_meta adcs_host_warnings)
if(ADCS_BUILD_TESTS)
  # The committed files generated from the registry must be what it generates now (regenerate with
  # `adcs_table_tool --write <repo root>` and commit them).
  add_test(NAME table_generated_current COMMAND adcs_table_tool --check ${CMAKE_SOURCE_DIR})
  set_tests_properties(table_generated_current PROPERTIES LABELS "table;static;REQ:TBL-06")
endif()
