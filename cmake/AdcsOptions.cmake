# Compiler flags shared by every target. The flight core gets the strict set (adcs_fsw_warnings);
# sanitizers and coverage are toggled by cache options so the presets stay declarative.

# Strict warnings for the C99 flight core (-Wdouble-promotion matters for the f32 build).
add_library(adcs_fsw_warnings INTERFACE)
target_compile_options(adcs_fsw_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion -Wconversion
  -Wstrict-prototypes -Wmissing-prototypes -Wundef -Wcast-qual -Wvla -Werror>)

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
