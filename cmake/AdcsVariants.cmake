# Numeric variants: the flight core is compiled once per variant from the same sources.
#   f64 -> ADCS_REAL_F64 (double), f32 -> ADCS_REAL_F32 (float), fix -> ADCS_REAL_FIX (integer, issue 8/11).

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
    set_tests_properties(${exe} PROPERTIES LABELS "fsw;${variant};${T_LABELS}"
      ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
    add_dependencies(adcs_fsw_tests ${exe})
  endforeach()
endfunction()
