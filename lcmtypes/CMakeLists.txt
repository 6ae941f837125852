# The interface contract: lcm-gen turns every .lcm here into C, C++ and Python under the build tree.
file(GLOB ADCS_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
adcs_lcm_generate(FILES ${ADCS_LCM_FILES})
