# lcm-gen code generation into the build tree (generated code is never committed).
#   ${ADCS_LCMGEN_DIR}/c       C sources + headers       -> library adcs_lcmtypes_c
#   ${ADCS_LCMGEN_DIR}/cpp     C++ headers (adcs/*.hpp)  -> interface adcs_lcmtypes_cpp
#   ${ADCS_LCMGEN_DIR}/python  Python package adcs/      -> target adcs_lcmtypes_py (harness PYTHONPATH)
set(ADCS_LCMGEN_DIR ${CMAKE_BINARY_DIR}/lcmgen)

function(adcs_lcm_generate)
  cmake_parse_arguments(G "" "" "FILES" ${ARGN})
  set(c_srcs)
  set(all_outputs ${ADCS_LCMGEN_DIR}/python/adcs/__init__.py)
  foreach(lcm_file IN LISTS G_FILES)
    get_filename_component(type ${lcm_file} NAME_WE)
    set(c_src ${ADCS_LCMGEN_DIR}/c/adcs_${type}.c)
    list(APPEND c_srcs ${c_src})
    list(APPEND all_outputs ${c_src} ${ADCS_LCMGEN_DIR}/c/adcs_${type}.h
         ${ADCS_LCMGEN_DIR}/cpp/adcs/${type}.hpp ${ADCS_LCMGEN_DIR}/python/adcs/${type}.py)
  endforeach()
  # One lcm-gen over every type, never one per type: lcm-gen rewrites the shared python/adcs/__init__.py by
  # reading it and appending its type's import, so parallel per-type commands race and can drop an import
  # (the package then exports a submodule where the class should be). The package is removed first so that a
  # type taken out of the contract does not survive in a stale __init__.py.
  add_custom_command(
    OUTPUT ${all_outputs}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${ADCS_LCMGEN_DIR}/python/adcs
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ADCS_LCMGEN_DIR}/c ${ADCS_LCMGEN_DIR}/cpp ${ADCS_LCMGEN_DIR}/python
    COMMAND ${LCM_GEN} --c --c-cpath ${ADCS_LCMGEN_DIR}/c --c-hpath ${ADCS_LCMGEN_DIR}/c
            --cpp --cpp-std c++11 --cpp-hpath ${ADCS_LCMGEN_DIR}/cpp
            --python --ppath ${ADCS_LCMGEN_DIR}/python ${G_FILES}
    DEPENDS ${G_FILES}
    COMMENT "lcm-gen the interface contract"
    VERBATIM)

  # Only this target lists the outputs as its own: the others depend on it. A Makefile generator runs the
  # rule once per target that lists its outputs, in parallel under -j, which is the same race again.
  add_custom_target(adcs_lcmtypes_gen DEPENDS ${all_outputs})

  add_library(adcs_lcmtypes_c STATIC ${c_srcs})
  target_include_directories(adcs_lcmtypes_c PUBLIC ${ADCS_LCMGEN_DIR}/c)
  target_link_libraries(adcs_lcmtypes_c PUBLIC PkgConfig::LCM)
  set_target_properties(adcs_lcmtypes_c PROPERTIES POSITION_INDEPENDENT_CODE ON)
  add_dependencies(adcs_lcmtypes_c adcs_lcmtypes_gen)

  add_library(adcs_lcmtypes_cpp INTERFACE)
  target_include_directories(adcs_lcmtypes_cpp INTERFACE ${ADCS_LCMGEN_DIR}/cpp)
  target_link_libraries(adcs_lcmtypes_cpp INTERFACE PkgConfig::LCM)
  add_dependencies(adcs_lcmtypes_cpp adcs_lcmtypes_gen)

  add_custom_target(adcs_lcmtypes_py ALL)
  add_dependencies(adcs_lcmtypes_py adcs_lcmtypes_gen)
endfunction()
