# Compiler flags shared by every target. The flight core gets the strict set (adcs_fsw_warnings);
# sanitizers and coverage are toggled by cache options so the presets stay declarative.

# Strict warnings for the C99 flight core (-Wdouble-promotion matters for the f32 build).
add_library(adcs_fsw_warnings INTERFACE)
target_compile_options(adcs_fsw_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion -Wconversion
  -Wstrict-prototypes -Wmissing-prototypes -Wundef -Wcast-qual -Wvla $<$<NOT:$<BOOL:${ADCS_COVERAGE_MCDC}>>:-Werror>>)
# The warnings gate is the GCC build (dev preset, tools/test); clang's MC/DC build only measures coverage,
# so its own extra diagnostics (e.g. -Wdouble-promotion on glibc's float NAN in the tests) do not stop it.

# Host C/C++ code outside the core (app, sim, tests): all warnings, errors on.
add_library(adcs_host_warnings INTERFACE)
target_compile_options(adcs_host_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Werror)

if(ADCS_SANITIZE)
  add_compile_options(-fsanitize=${ADCS_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${ADCS_SANITIZE})
endif()

if(ADCS_COVERAGE)
  add_compile_options(--coverage -O0)
  add_link_options(--coverage)
endif()

# Source-based coverage with MC/DC (clang >= 18; the mcdc preset selects clang-19, docs/verification.md).
if(ADCS_COVERAGE_MCDC)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR CMAKE_C_COMPILER_VERSION VERSION_LESS 18)
    message(FATAL_ERROR "ADCS_COVERAGE_MCDC needs clang >= 18 (cmake --preset mcdc uses clang-19)")
  endif()
  add_compile_options(-fprofile-instr-generate -fcoverage-mapping -fcoverage-mcdc -O0)
  add_link_options(-fprofile-instr-generate)
endif()
