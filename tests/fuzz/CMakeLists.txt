# libFuzzer targets (docs/fuzzing.md), built by the fuzz preset (clang-19, every library instrumented with
# -fsanitize=fuzzer-no-link,address,undefined and -fno-sanitize-recover=all: ADCS_SANITIZE). Each target is an
# executable linked with -fsanitize=fuzzer; tools/fuzz runs them. ctest (label fuzz) replays, without fuzzing,
# the committed seed corpus (fuzz_corpus_<target>) and each minimised crash input (fuzz_regress_<target>_<file>).
set(fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})

# adcs_fuzz_target(<name> SOURCES <files> LIBS <libs> REQ <ids>)
function(adcs_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;REQ" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${fuzz_dir})
  target_link_libraries(${name} PRIVATE ${F_LIBS} adcs_host_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz/bin)
  set(labels fuzz)
  foreach(id IN LISTS F_REQ)
    list(APPEND labels "REQ:${id}")
  endforeach()
  set(env "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1")
  # Files, not directories: libFuzzer runs each once and fuzzes nothing (and stops at the first crash, hence
  # one test per regression file).
  file(GLOB seeds CONFIGURE_DEPENDS ${fuzz_dir}/corpus/${name}/*)
  if(seeds)
    add_test(NAME fuzz_corpus_${name} COMMAND ${name} ${seeds})
    set_tests_properties(fuzz_corpus_${name} PROPERTIES LABELS "${labels}" ENVIRONMENT "${env}")
  endif()
  file(GLOB regressions CONFIGURE_DEPENDS ${fuzz_dir}/regressions/${name}/*)
  foreach(f IN LISTS regressions)
    get_filename_component(case ${f} NAME)
    add_test(NAME fuzz_regress_${name}_${case} COMMAND ${name} ${f})
    set_tests_properties(fuzz_regress_${name}_${case} PROPERTIES LABELS "${labels}" ENVIRONMENT "${env}")
  endforeach()
  set_property(GLOBAL APPEND PROPERTY ADCS_FUZZ_TARGETS ${name})
endfunction()

# The flight core without comparison tracing: on its numeric code trace-cmp cost ~60 % of the time of a step
# (perf) and finds nothing the structured inputs do not reach; edge coverage stays.
foreach(variant IN LISTS ADCS_VARIANTS)
  target_compile_options(adcs_fsw_${variant} PRIVATE -fno-sanitize-coverage=trace-cmp)
endforeach()

foreach(variant IN LISTS ADCS_VARIANTS)
  adcs_fuzz_target(fsw_step_${variant} SOURCES fuzz_fsw_step.c LIBS adcs_fsw_${variant} m
    REQ FSW-IN-03 FSW-IN-08 FSW-IN-14 FSW-WHL-02)
  adcs_fuzz_target(lcm_decode_${variant} SOURCES fuzz_lcm_decode.c LIBS adcs_fsw_app_${variant} m
    REQ FSW-LINK-01 LINK-CONV-01)
  adcs_fuzz_target(table_load_${variant} SOURCES fuzz_table_load.c LIBS adcs_fsw_app_${variant} m
    REQ FSW-PARAM-01 FSW-PARAM-03)
endforeach()
adcs_fuzz_target(frame SOURCES fuzz_frame.c LIBS adcs_frame REQ FSW-LINK-02)
if(ADCS_BUILD_SIM)
  adcs_fuzz_target(scenario SOURCES fuzz_scenario.cpp LIBS adcs_sim REQ SIM-SCN-03)
endif()

# Seed writer (not a fuzzer): tools/fuzz --regen-seeds runs it into tests/fuzz/corpus/.
list(GET ADCS_VARIANTS 0 seed_variant)
add_executable(adcs_fuzz_seeds fuzz_seeds.c)
target_link_libraries(adcs_fuzz_seeds PRIVATE adcs_fsw_app_${seed_variant} adcs_frame adcs_host_warnings)
set_target_properties(adcs_fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz/bin)

get_property(targets GLOBAL PROPERTY ADCS_FUZZ_TARGETS)
add_custom_target(adcs_fuzz DEPENDS ${targets} adcs_fuzz_seeds)
