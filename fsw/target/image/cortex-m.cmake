# The part of the Cortex-M toolchain files (cortex-m4f.cmake, cortex-m3.cmake) that does not depend on the core:
# bare-metal arm-none-eabi-gcc + newlib-nano with the project's own startup. The including file sets
# CMAKE_SYSTEM_PROCESSOR and ADCS_TARGET_FLAGS (core, FPU and float ABI) first.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY) # no startup code exists during compiler checks
set(CMAKE_C_FLAGS_INIT "${ADCS_TARGET_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${ADCS_TARGET_FLAGS} -nostartfiles --specs=nano.specs -Wl,--gc-sections")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
