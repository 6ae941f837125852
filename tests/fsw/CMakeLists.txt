# One CMocka runner per flight-core module, registered once per numeric variant (adcs_add_fsw_test); the
# fixed-point primitives' test only where they exist (the fix variant).
file(GLOB ADCS_FSW_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_adcs_*.c)
foreach(src IN LISTS ADCS_FSW_TESTS)
  get_filename_component(name ${src} NAME_WE)
  if(name STREQUAL "test_adcs_real_fix")
    adcs_add_fsw_test(NAME ${name} SOURCES ${src} VARIANTS fix)
  else()
    adcs_add_fsw_test(NAME ${name} SOURCES ${src})
  endif()
endforeach()

# The constants of the fixed-point sin/cos/atan2 kernels equal those computed by tools/fix_tables.py (exact
# integer arithmetic).
if("fix" IN_LIST ADCS_VARIANTS)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_test(NAME fix_tables_check
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/fix_tables.py --check ${CMAKE_SOURCE_DIR}/fsw/src/adcs_real_fix.c)
  set_tests_properties(fix_tables_check PROPERTIES LABELS "fix;REQ:FSW-NUM-01")
endif()
