# PIL tests (docs/pil.md). The framing test is host-only and always runs. The emulator tests need the
# arm-none-eabi image and qemu-system-arm; without them they are registered anyway and exit 77, which
# ctest reports as "Skipped" (not run), never as passed.
add_executable(test_adcs_frame test_adcs_frame.c)
target_link_libraries(test_adcs_frame PRIVATE adcs_frame PkgConfig::CMOCKA adcs_host_warnings)
target_include_directories(test_adcs_frame PRIVATE ${CMAKE_SOURCE_DIR}/tests/common)
add_test(NAME test_adcs_frame COMMAND test_adcs_frame)
set_tests_properties(test_adcs_frame PROPERTIES LABELS "pil;frame")
adcs_cmocka_test(test_adcs_frame test_adcs_frame)

if(ADCS_PIL_IMAGE AND ADCS_QEMU_ARM AND ADCS_BUILD_SIM)
  # ADCS_PIL_IMAGES: every image, ":"-separated like PATH (a ";" would split the ENVIRONMENT list).
  string(REPLACE ";" ":" pil_images "${ADCS_PIL_IMAGES}")
  set(pil_env "ADCS_BUILD_DIR=${CMAKE_BINARY_DIR};ADCS_PIL_IMAGE=${ADCS_PIL_IMAGE};ADCS_PIL_IMAGES=${pil_images};ADCS_QEMU=${ADCS_QEMU_ARM}")
else()
  set(pil_env "ADCS_BUILD_DIR=${CMAKE_BINARY_DIR};ADCS_PIL_SKIP=arm-none-eabi-gcc, qemu-system-arm or the sim not available (tools/bootstrap --pil)")
endif()
# Target image alone: bad frames answered with error frames, counters, clean exit.
add_test(NAME pil_target_frames
  COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_pil_target.py)
# Closed loop over LCM with the bridge (private network namespace): equality with the host f32 core and
# the bridge surviving the emulator's exit.
add_test(NAME pil_closed_loop
  COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run ${CMAKE_SOURCE_DIR}/.venv/bin/python -m pytest -q -p no:cacheprovider
          ${CMAKE_CURRENT_SOURCE_DIR}/test_pil_loop.py)
# Serial transport: the bridge on a pty behind a fault-injecting relay (counters, recovery, bit-identity, a dead
# link), and the closed loop over QEMU's UART (--port qemu).
add_test(NAME pil_serial
  COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run ${CMAKE_SOURCE_DIR}/.venv/bin/python -m pytest -q -p no:cacheprovider
          ${CMAKE_CURRENT_SOURCE_DIR}/test_pil_serial.py)
# The fixed-point core on the emulated Cortex-M3 (mps2-an385): closed loop and its bit-exact replay.
add_test(NAME pil_closed_loop_cortex-m3
  COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run ${CMAKE_SOURCE_DIR}/.venv/bin/python -m pytest -q -p no:cacheprovider
          ${CMAKE_CURRENT_SOURCE_DIR}/test_pil_m3.py)
# The default 300 s scenario on the target and its replay through the host core: every step bit-equal.
add_test(NAME pil_full_run
  COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run ${CMAKE_SOURCE_DIR}/.venv/bin/python -m pytest -q -s -p no:cacheprovider
          ${CMAKE_CURRENT_SOURCE_DIR}/test_pil_full_run.py)
set(pil_tests pil_target_frames pil_closed_loop pil_serial pil_closed_loop_cortex-m3 pil_full_run)
set_tests_properties(${pil_tests} PROPERTIES LABELS "pil;pytest" TIMEOUT 600 SKIP_RETURN_CODE 77)
# Timed (run + replay under 60 s per pair): alone, so that the other tests of a parallel ctest do not take its cores.
set_tests_properties(pil_full_run PROPERTIES RUN_SERIAL TRUE)
# Per-case results for the requirement trace (tools/trace): pytest's JUnit XML, one file per ctest entry.
foreach(t ${pil_tests})
  set_tests_properties(${t} PROPERTIES
    ENVIRONMENT "${pil_env};PYTEST_ADDOPTS=--rootdir=${CMAKE_SOURCE_DIR} --junitxml=${ADCS_JUNIT_DIR}/pytest/${t}.xml")
endforeach()

# No floating-point operation in adcs_fsw_step of the fix build (docs/fixed-point.md): the
# core cross-built for Cortex-M3 soft-float with adcs_fsw_step as the only root links no __aeabi_f*/d*
# helper at -O2 and -Os. Control: the f32 build linked the same way must pull them in (its report of the
# helpers found is required), which shows the check can fail. Exit 2 (toolchain missing) is not mapped to skip: bootstrap --pil installs it.
find_program(ADCS_ARM_GCC arm-none-eabi-gcc)
if(ADCS_ARM_GCC)
  foreach(opt O2 Os)
    add_test(NAME nofloat_step_fix_${opt}
      COMMAND ${CMAKE_SOURCE_DIR}/tools/check_nofloat fix ${CMAKE_CURRENT_BINARY_DIR}/nofloat_${opt} -${opt})
    set_tests_properties(nofloat_step_fix_${opt} PROPERTIES LABELS "nofloat;fix;REQ:FSW-NUM-03")
  endforeach()
  add_test(NAME nofloat_control_f32
    COMMAND ${CMAKE_SOURCE_DIR}/tools/check_nofloat f32 ${CMAKE_CURRENT_BINARY_DIR}/nofloat_f32 -O2)
  # The control must fail for the right reason (helpers found), not because the check itself broke.
  set_tests_properties(nofloat_control_f32 PROPERTIES LABELS "nofloat;f32;REQ:FSW-NUM-03"
    PASS_REGULAR_EXPRESSION "[1-9][0-9]* floating-point helper\\(s\\) linked into adcs_fsw_step: __")
  # Instructions per call of the fixed-point primitives and of six filter kernels (Q23.40, q31 and f32 soft-float on
  # the M3, f32 on the M4F), docs/fixed-point.md: prints the figures; fails when a target's results differ from the
  # host's or a q31 kernel saturates.
  if(ADCS_QEMU_ARM)
    add_test(NAME fix_bench
      COMMAND ${CMAKE_SOURCE_DIR}/tools/fix_bench/run --out ${CMAKE_CURRENT_BINARY_DIR}/fix_bench
              --json ${CMAKE_CURRENT_BINARY_DIR}/fix_bench/fix_bench.json)
    set_tests_properties(fix_bench PROPERTIES LABELS "bench;fix" TIMEOUT 300)
  endif()
endif()
