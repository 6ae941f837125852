# Processor-in-the-loop (docs/pil.md): framing library (host + target), host bridge, and, when the
# arm-none-eabi toolchain is installed (tools/bootstrap --pil), the Cortex-M4F and Cortex-M3 images as separate
# cross sub-builds (ExternalProject with image/cortex-m4f.cmake or image/cortex-m3.cmake). Without the toolchain the host build is
# unchanged and the pil tests report "not run".

# Framing, shared with the target image (adcs_frame.c is compiled again there).
add_library(adcs_frame STATIC adcs_frame.c)
target_include_directories(adcs_frame PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(adcs_frame PUBLIC adcs_table PRIVATE adcs_fsw_warnings)

# Host bridge between LCM and the emulator (the f32 codec validates what it forwards).
if("f32" IN_LIST ADCS_VARIANTS)
  add_executable(adcs_pil_bridge bridge/adcs_pil_bridge.c)
  target_link_libraries(adcs_pil_bridge PRIVATE adcs_frame adcs_fsw_app_f32 adcs_host_warnings)
endif()

find_program(ADCS_ARM_GCC arm-none-eabi-gcc)
find_program(ADCS_ARM_SIZE arm-none-eabi-size)
find_program(ADCS_QEMU_ARM qemu-system-arm)
option(ADCS_PIL "Build the PIL image when arm-none-eabi-gcc is installed" ON)
set(ADCS_PIL_IMAGE "")
if(ADCS_PIL AND ADCS_ARM_GCC AND ADCS_ARM_SIZE AND "f32" IN_LIST ADCS_VARIANTS)
  # lcm-gen C without pub/sub (encode/decode only) plus LCM's header-only core types, for the target.
  set(nopubsub ${ADCS_LCMGEN_DIR}/c-nopubsub)
  find_file(ADCS_LCM_CORETYPES lcm/lcm_coretypes.h HINTS ${LCM_INCLUDE_DIRS} REQUIRED)
  file(GLOB lcm_files CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/lcmtypes/*.lcm)
  set(outs ${nopubsub}/lcm/lcm_coretypes.h)
  foreach(f IN LISTS lcm_files)
    get_filename_component(type ${f} NAME_WE)
    list(APPEND outs ${nopubsub}/adcs_${type}.c ${nopubsub}/adcs_${type}.h)
  endforeach()
  add_custom_command(OUTPUT ${outs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${nopubsub}/lcm
    COMMAND ${CMAKE_COMMAND} -E copy ${ADCS_LCM_CORETYPES} ${nopubsub}/lcm/lcm_coretypes.h
    COMMAND ${LCM_GEN} --c --c-no-pubsub --c-cpath ${nopubsub} --c-hpath ${nopubsub} ${lcm_files}
    DEPENDS ${lcm_files} ${ADCS_LCM_CORETYPES}
    COMMENT "lcm-gen --c-no-pubsub (PIL target)" VERBATIM)
  add_custom_target(adcs_lcmgen_nopubsub DEPENDS ${outs})

  # One image per (variant, target), each a cross sub-build with its target's toolchain file, all at the same
  # optimisation (CMAKE_BUILD_TYPE Release: -O3). The M4F runs f32 on its FPU; the M3 (no FPU) runs fix and
  # f32/f64 in soft-float (docs/pil.md).
  include(ExternalProject)
  set(ADCS_PIL_IMAGES "")
  foreach(pair f32:cortex-m4f fix:cortex-m3 f32:cortex-m3 f64:cortex-m3)
    string(REPLACE ":" ";" vt ${pair})
    list(GET vt 0 v)
    list(GET vt 1 t)
    set(name ${v}_${t})
    set(img_bin ${CMAKE_CURRENT_BINARY_DIR}/image/${name})
    ExternalProject_Add(adcs_pil_image_${name}
      SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/image
      BINARY_DIR ${img_bin}
      CMAKE_GENERATOR ${CMAKE_GENERATOR}
      CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${CMAKE_CURRENT_SOURCE_DIR}/image/${t}.cmake
                 -DCMAKE_BUILD_TYPE=Release -DADCS_ROOT=${CMAKE_SOURCE_DIR} -DADCS_LCMGEN_NOPUBSUB=${nopubsub}
                 -DADCS_PIL_VARIANT=${v} -DADCS_PIL_TARGET=${t}
      BUILD_ALWAYS ON # the sub-build's own dependency scan decides what to rebuild
      BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR> --parallel 2 # shared CI cores
      INSTALL_COMMAND ""
      DEPENDS adcs_lcmgen_nopubsub
      BUILD_BYPRODUCTS ${img_bin}/adcs_pil_${name}.elf ${img_bin}/adcs_pil_${name}_uart.elf
                       ${img_bin}/adcs_pil_${name}_board.elf)
    list(APPEND ADCS_PIL_IMAGES ${img_bin}/adcs_pil_${name}.elf)
  endforeach()
  add_custom_target(adcs_pil_image DEPENDS adcs_pil_image_f32_cortex-m4f adcs_pil_image_fix_cortex-m3
                                           adcs_pil_image_f32_cortex-m3 adcs_pil_image_f64_cortex-m3)
  # The f32 Cortex-M4F image: the one the single-image tests (target frames, emulator exit) run.
  set(ADCS_PIL_IMAGE ${CMAKE_CURRENT_BINARY_DIR}/image/f32_cortex-m4f/adcs_pil_f32_cortex-m4f.elf)
  message(STATUS "PIL: Cortex-M4F and Cortex-M3 images enabled (${ADCS_ARM_GCC})")
else()
  set(ADCS_PIL_IMAGES "")
  message(STATUS "PIL: arm-none-eabi-gcc not found or ADCS_PIL=OFF, PIL images skipped (tools/bootstrap --pil)")
endif()
set(ADCS_PIL_IMAGE "${ADCS_PIL_IMAGE}" CACHE INTERNAL "PIL image (empty: toolchain absent)")
set(ADCS_PIL_IMAGES "${ADCS_PIL_IMAGES}" CACHE INTERNAL "every PIL image (empty: toolchain absent)")
