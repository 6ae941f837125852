# Numeric variants: the flight core is compiled once per variant from the same sources.
#   f64 -> ADCS_REAL_F64 (double), f32 -> ADCS_REAL_F32 (float), fix -> ADCS_REAL_FIX (integer, docs/fixed-point.md).

function(adcs_variant_define variant out_var)
  if(variant STREQUAL "f64")
    set(${out_var} ADCS_REAL_F64 PARENT_SCOPE)
  elseif(variant STREQUAL "f32")
    set(${out_var} ADCS_REAL_F32 PARENT_SCOPE)
  elseif(variant STREQUAL "fix")
    set(${out_var} ADCS_REAL_FIX PARENT_SCOPE)
  else()
    message(FATAL_ERROR "Unknown numeric variant '${variant}' (expected f64, f32 or fix)")
  endif()
endfunction()

# CMocka results per case for the requirement trace (tools/trace, docs/review.md): with ADCS_TEST_JUNIT every
# runner writes JUnit XML to build/<preset>/evidence/junit/cmocka/<runner>.xml (the failure messages go there,
# not to the console); OFF gives the readable console output. CMocka never overwrites an existing XML file, so
# the fixture adcs_junit_clean empties the folder before the runners of a ctest run.
option(ADCS_TEST_JUNIT "CMocka runners write JUnit XML under build/<preset>/evidence/junit/cmocka" ON)
set(ADCS_JUNIT_DIR ${CMAKE_BINARY_DIR}/evidence/junit CACHE INTERNAL "JUnit results of the test runs")

# adcs_cmocka_test(<ctest name> <runner executable name>): output format of a CMocka ctest entry, label cmocka.
function(adcs_cmocka_test test exe)
  if(ADCS_TEST_JUNIT)
    set_tests_properties(${test} PROPERTIES FIXTURES_REQUIRED adcs_junit
      ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=XML;CMOCKA_XML_FILE=${ADCS_JUNIT_DIR}/cmocka/${exe}.xml")
  else()
    set_tests_properties(${test} PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
  endif()
  set_property(TEST ${test} APPEND PROPERTY LABELS cmocka)
endfunction()

# adcs_add_fsw_test(NAME <name> SOURCES <files...> [LABELS <labels...>] [VARIANTS <variants...>])
# Builds one CMocka runner per variant (<name>_<variant>) linked to adcs_fsw_<variant> and registers it
# with ctest under the same name, labelled "fsw" and "<variant>". VARIANTS restricts the runner to the
# variants it applies to (default: every one of ADCS_VARIANTS). Every runner is a dependency of the target
# adcs_fsw_tests (build them all: cmake --build <dir> --target adcs_fsw_tests).
string(REPLACE ";" "|" ADCS_VARIANTS_REGEX "${ADCS_VARIANTS}")

function(adcs_add_fsw_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LABELS;VARIANTS" ${ARGN})
  if(NOT TARGET adcs_fsw_tests)
    add_custom_target(adcs_fsw_tests)
  endif()
  set(variants ${ADCS_VARIANTS})
  if(T_VARIANTS)
    set(variants ${T_VARIANTS})
    list(FILTER variants INCLUDE REGEX "^(${ADCS_VARIANTS_REGEX})$")
  endif()
  foreach(variant IN LISTS variants)
    set(exe ${T_NAME}_${variant})
    add_executable(${exe} ${T_SOURCES})
    target_link_libraries(${exe} PRIVATE adcs_fsw_${variant} PkgConfig::CMOCKA adcs_fsw_warnings m)
    target_include_directories(${exe} PRIVATE ${CMAKE_SOURCE_DIR}/tests/common)
    # Tests (not flight code) are C11: adcs_test.h uses _Generic to read fixed-point scalars.
    set_target_properties(${exe} PROPERTIES C_STANDARD 11)
    add_test(NAME ${exe} COMMAND ${exe})
    set_tests_properties(${exe} PROPERTIES LABELS "fsw;${variant};${T_LABELS}")
    adcs_cmocka_test(${exe} ${exe})
    add_dependencies(adcs_fsw_tests ${exe})
  endforeach()
endfunction()
