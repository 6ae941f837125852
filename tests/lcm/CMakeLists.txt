# Interface-contract tests over the generated C bindings.
add_executable(test_lcm_contract test_lcm_contract.c)
target_link_libraries(test_lcm_contract PRIVATE adcs_lcmtypes_c PkgConfig::CMOCKA)
add_test(NAME lcm_contract COMMAND test_lcm_contract ${CMAKE_SOURCE_DIR}/tests/golden/lcm_fingerprints.txt)

# Multicast over loopback in a private network namespace; each LCM test gets its own port (77xx).
add_executable(test_lcm_loopback test_lcm_loopback.c)
target_link_libraries(test_lcm_loopback PRIVATE adcs_lcmtypes_c PkgConfig::CMOCKA)
add_test(NAME lcm_loopback COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run
         $<TARGET_FILE:test_lcm_loopback> "udpm://239.255.76.67:7701?ttl=0")
set_tests_properties(lcm_contract lcm_loopback PROPERTIES LABELS "lcm" ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")

# The FSW app codec per numeric variant: run check of the link (nonce, sequence) and checked conversions of every
# decoded input field (docs/security.md); the sanitize preset runs it under UBSan with float-cast-overflow.
foreach(variant IN LISTS ADCS_VARIANTS)
  add_executable(test_app_codec_${variant} test_app_codec.c)
  target_link_libraries(test_app_codec_${variant} PRIVATE adcs_fsw_app_${variant} PkgConfig::CMOCKA adcs_fsw_warnings m)
  target_include_directories(test_app_codec_${variant} PRIVATE ${CMAKE_SOURCE_DIR}/tests/common)
  set_target_properties(test_app_codec_${variant} PROPERTIES C_STANDARD 11) # adcs_test.h uses _Generic
  add_test(NAME app_codec_${variant} COMMAND test_app_codec_${variant})
  set_tests_properties(app_codec_${variant} PROPERTIES LABELS "lcm;${variant}"
    ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
endforeach()
