# Flight core: the same sources compiled once per numeric variant into adcs_fsw_<variant>.
# No heap, no I/O, no globals: the library must link without malloc/free (checked by tools/bench_fsw).
file(GLOB ADCS_FSW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c ${CMAKE_CURRENT_SOURCE_DIR}/cfg/*.c)

add_subdirectory(table)

foreach(variant IN LISTS ADCS_VARIANTS)
  adcs_variant_define(${variant} def)
  add_library(adcs_fsw_${variant} STATIC ${ADCS_FSW_SOURCES})
  target_include_directories(adcs_fsw_${variant} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/inc ${CMAKE_CURRENT_SOURCE_DIR}/cfg)
  target_compile_definitions(adcs_fsw_${variant} PUBLIC ${def})
  # -ffp-contract=off: no fused multiply-add, so host and target builds round identically.
  # -fno-math-errno: sqrt compiles to the FPU instruction (no errno path); it is correctly rounded either way.
  # -fstack-usage / -fcallgraph-info=su: per-function frames (.su) and GCC's call graph with them (.ci), from
  # which tools/stack_report.py computes the deepest call path of adcs_fsw_step (the step's stack bound).
  # -fno-tree-loop-distribute-patterns: short zeroing/copy loops stay inline stores instead of becoming calls to
  # memset/memcpy (the step then needs no libc routine; newlib-nano's byte-wise memset cost 92 instructions
  # per step on the Cortex-M4F).
  target_compile_options(adcs_fsw_${variant} PRIVATE -ffp-contract=off -fno-math-errno -fstack-usage)
  if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
    target_compile_options(adcs_fsw_${variant} PRIVATE -fno-tree-loop-distribute-patterns) # GCC only (clang: mcdc)
  endif()
  if(CMAKE_C_COMPILER_ID STREQUAL "GNU" AND CMAKE_C_COMPILER_VERSION VERSION_GREATER_EQUAL 10)
    target_compile_options(adcs_fsw_${variant} PRIVATE -fcallgraph-info=su)
  endif()
  target_link_libraries(adcs_fsw_${variant} PRIVATE adcs_fsw_warnings PUBLIC adcs_table m)
  set_target_properties(adcs_fsw_${variant} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endforeach()
add_subdirectory(app)
add_subdirectory(target) # PIL: framing, bridge, Cortex-M4F image (docs/pil.md)

# Host benchmark (tools/bench_fsw.c) per variant, and a ctest entry labelled "bench" that prints
# ns/step, sizeof(state), stack per function from the .su files and the no-heap nm check (tools/stack_report.py).
foreach(variant IN LISTS ADCS_VARIANTS)
  add_executable(adcs_bench_fsw_${variant} ${CMAKE_SOURCE_DIR}/tools/bench_fsw.c)
  target_link_libraries(adcs_bench_fsw_${variant} PRIVATE adcs_fsw_${variant} adcs_host_warnings m)
  if(ADCS_BUILD_TESTS)
    find_package(Python3 COMPONENTS Interpreter REQUIRED)
    add_test(NAME adcs_bench_fsw_${variant}
      COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/tools/stack_report.py
        --bench $<TARGET_FILE:adcs_bench_fsw_${variant}>
        --lib $<TARGET_FILE:adcs_fsw_${variant}>
        --su-dir ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/adcs_fsw_${variant}.dir
        --variant ${variant} --assert-step-stack)
    # The step's stack budget is asserted for every variant (MIS-MEM-01).
    set_tests_properties(adcs_bench_fsw_${variant} PROPERTIES LABELS "bench;${variant};REQ:MIS-MEM-03;REQ:MIS-MEM-01")
  endif()
endforeach()
