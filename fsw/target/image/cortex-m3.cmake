# CMake toolchain file: bare-metal Cortex-M3 (no FPU; arm-none-eabi-gcc + newlib-nano), used by the PIL sub-build.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR cortex-m3)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY) # no startup code exists during compiler checks
# No FPU: float and double arithmetic are libgcc's soft-float routines (__aeabi_f*, __aeabi_d*), correctly
# rounded IEEE; the fix core uses integer instructions only. No fused multiply-add, as on the host.
set(ADCS_TARGET_FLAGS "-mcpu=cortex-m3 -mthumb -mfloat-abi=soft -ffp-contract=off")
set(CMAKE_C_FLAGS_INIT "${ADCS_TARGET_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${ADCS_TARGET_FLAGS} -nostartfiles --specs=nano.specs -Wl,--gc-sections")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
