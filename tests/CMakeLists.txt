# Test tree mirrors the source tree: tests/fsw for the flight core (CMocka, every variant),
# tests/sim for the simulator (GoogleTest), tests/lcm for the interface contract, tests/static for analysis.
# Empties the CMocka JUnit folder before the runners that write into it (fixture adcs_junit, cmake/AdcsVariants.cmake).
add_test(NAME adcs_junit_clean
  COMMAND sh -c "rm -rf '${ADCS_JUNIT_DIR}/cmocka' && mkdir -p '${ADCS_JUNIT_DIR}/cmocka'")
set_tests_properties(adcs_junit_clean PROPERTIES FIXTURES_SETUP adcs_junit LABELS "setup")
add_subdirectory(fsw)
add_subdirectory(lcm)
add_subdirectory(static)
add_subdirectory(target) # PIL: framing, Cortex-M4F image under QEMU, closed loop (docs/pil.md)
if(ADCS_BUILD_SIM)
  add_subdirectory(sim)
  add_subdirectory(integration)
endif()
