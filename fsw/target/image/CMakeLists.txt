# PIL image for QEMU mps2-an386 (Cortex-M4F) or mps2-an385 (Cortex-M3): the flight core of one numeric variant,
# the host app's codec compiled for that variant, the lcm-gen C encoders without pub/sub, the framing and the
# project's own startup code. Configured by fsw/target once per (variant, target) with the target's toolchain
# file (cortex-m4f.cmake or cortex-m3.cmake; never part of the host build itself). Output:
# adcs_pil_<variant>_<target>.elf (and .map, .size).
cmake_minimum_required(VERSION 3.25)
project(adcs_pil_image LANGUAGES C)

set(ADCS_ROOT "" CACHE PATH "repository root")
set(ADCS_LCMGEN_NOPUBSUB "" CACHE PATH "lcm-gen --c-no-pubsub output (with lcm/lcm_coretypes.h)")
set(ADCS_PIL_VARIANT f32 CACHE STRING "numeric variant of the core in the image")
set(ADCS_PIL_TARGET cortex-m4f CACHE STRING "target processor: cortex-m4f or cortex-m3 (with its toolchain file)")
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(ADCS_PIL_VARIANT STREQUAL "f32")
  set(def ADCS_REAL_F32)
elseif(ADCS_PIL_VARIANT STREQUAL "fix")
  set(def ADCS_REAL_FIX)
elseif(ADCS_PIL_VARIANT STREQUAL "f64")
  set(def ADCS_REAL_F64)
else()
  message(FATAL_ERROR "PIL image: variant ${ADCS_PIL_VARIANT} not supported (f32, fix, f64)")
endif()
if(NOT ADCS_PIL_TARGET MATCHES "^(cortex-m4f|cortex-m3)$")
  message(FATAL_ERROR "PIL image: target ${ADCS_PIL_TARGET} not supported (cortex-m4f, cortex-m3)")
endif()
set(elf adcs_pil_${ADCS_PIL_VARIANT}_${ADCS_PIL_TARGET})

# The table library (image check, CRC-32, UYS-1 default image) is part of the flight image too.
file(GLOB core_srcs CONFIGURE_DEPENDS ${ADCS_ROOT}/fsw/src/*.c ${ADCS_ROOT}/fsw/cfg/*.c)
# The table image (check, CRC, UYS-1 default): variant independent, no strings (not adcs_table_meta.c).
list(APPEND core_srcs ${ADCS_ROOT}/fsw/table/adcs_table_image.c ${ADCS_ROOT}/fsw/table/adcs_cfg_uys1_image.c)
file(GLOB lcm_srcs CONFIGURE_DEPENDS ${ADCS_LCMGEN_NOPUBSUB}/*.c)
set(strict -Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion -Wconversion -Wstrict-prototypes
    -Wmissing-prototypes -Wundef -Wcast-qual -Wvla -Werror)

# Flight core: the host library's flags (fsw/CMakeLists.txt), cross-compiled.
add_library(adcs_core STATIC ${core_srcs})
target_include_directories(adcs_core PUBLIC ${ADCS_ROOT}/fsw/inc ${ADCS_ROOT}/fsw/cfg)
target_compile_definitions(adcs_core PUBLIC ${def})
# -g: line tables for tools/pil_profile --lines (debug sections are not loaded: the code is the same).
target_compile_options(adcs_core PRIVATE ${strict} -fno-math-errno -fno-tree-loop-distribute-patterns
                       -fstack-usage -fcallgraph-info=su -g)
target_link_libraries(adcs_core PUBLIC m)

# Generated LCM encoders (not ours: default warnings) and the host app codec (messages and table).
add_library(adcs_lcm STATIC ${lcm_srcs})
target_include_directories(adcs_lcm SYSTEM PUBLIC ${ADCS_LCMGEN_NOPUBSUB})
add_library(adcs_codec STATIC ${ADCS_ROOT}/fsw/app/adcs_app_codec.c ${ADCS_ROOT}/fsw/app/adcs_app_table.c)
target_include_directories(adcs_codec PUBLIC ${ADCS_ROOT}/fsw/app)
target_link_libraries(adcs_codec PUBLIC adcs_core adcs_lcm)
target_compile_options(adcs_codec PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Werror -fstack-usage)

# One image per frame channel (docs/pil.md, "Transport"); the core and codec libraries are shared:
#   <elf>.elf        semihosting stdin/stdout (QEMU; the bridge's pipes)
#   <elf>_uart.elf   UART0 (QEMU -serial: a pty, a socket); exit status still reported by semihosting
#   <elf>_board.elf  UART0 and no semihosting at all (no BKPT): a real board
set(ADCS_PIL_BAUD 115200 CACHE STRING "[bit/s] UART baud rate of the UART images")
function(adcs_pil_image name chan_uart semihosting)
  add_executable(${name}.elf
    adcs_target_startup.c adcs_target_bsp.c adcs_target_syscalls.c adcs_target_main.c ${ADCS_ROOT}/fsw/target/adcs_frame.c)
  target_include_directories(${name}.elf PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${ADCS_ROOT}/fsw/target)
  target_compile_definitions(${name}.elf PRIVATE ADCS_TARGET_CHAN_UART=${chan_uart}
                             ADCS_TARGET_SEMIHOSTING=${semihosting} ADCS_TARGET_BAUD=${ADCS_PIL_BAUD}UL)
  target_compile_options(${name}.elf PRIVATE ${strict} -fstack-usage)
  target_link_libraries(${name}.elf PRIVATE adcs_codec m)
  target_link_options(${name}.elf PRIVATE -T${CMAKE_CURRENT_SOURCE_DIR}/mps2.ld -Wl,-Map=${name}.map)
  set_target_properties(${name}.elf PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mps2.ld)
  add_custom_command(TARGET ${name}.elf POST_BUILD COMMAND arm-none-eabi-size ${name}.elf > ${name}.size VERBATIM)
endfunction()
adcs_pil_image(${elf} 0 1)
adcs_pil_image(${elf}_uart 1 1)
adcs_pil_image(${elf}_board 1 0)
