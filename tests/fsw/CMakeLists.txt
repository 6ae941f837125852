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
