# CMake toolchain file: bare-metal Cortex-M4F (arm-none-eabi-gcc + newlib-nano), used by the PIL sub-build.
set(CMAKE_SYSTEM_PROCESSOR cortex-m4)
# FPv4-SP single-precision FPU, hard-float ABI; no fused multiply-add so results round as on the host f32.
set(ADCS_TARGET_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -ffp-contract=off")
include(${CMAKE_CURRENT_LIST_DIR}/cortex-m.cmake)
