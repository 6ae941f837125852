# Test tree mirrors the source tree: tests/fsw for the flight core (CMocka, every variant),
# tests/sim for the simulator (GoogleTest), tests/lcm for the interface contract, tests/static for analysis.
add_subdirectory(fsw)
add_subdirectory(lcm)
add_subdirectory(static)
add_subdirectory(target) # PIL: framing, Cortex-M4F image under QEMU, closed loop (docs/pil.md)
if(ADCS_BUILD_SIM)
  add_subdirectory(sim)
  add_subdirectory(integration)
endif()
