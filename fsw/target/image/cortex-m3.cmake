# CMake toolchain file: bare-metal Cortex-M3 (no FPU; arm-none-eabi-gcc + newlib-nano), used by the PIL sub-build.
set(CMAKE_SYSTEM_PROCESSOR cortex-m3)
# No FPU: float and double arithmetic are libgcc's soft-float routines (__aeabi_f*, __aeabi_d*), correctly
# rounded IEEE; the fix core uses integer instructions only. No fused multiply-add, as on the host.
set(ADCS_TARGET_FLAGS "-mcpu=cortex-m3 -mthumb -mfloat-abi=soft -ffp-contract=off")
include(${CMAKE_CURRENT_LIST_DIR}/cortex-m.cmake)
