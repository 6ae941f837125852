# Closed-loop sim node, one per flight-core variant (the in-process link calls that variant's core).
foreach(variant IN LISTS ADCS_VARIANTS)
  add_executable(adcs_sim_node_${variant} ${CMAKE_CURRENT_LIST_DIR}/sim_node.cpp)
  target_link_libraries(adcs_sim_node_${variant} PRIVATE adcs_sim adcs_fsw_app_${variant} adcs_host_warnings)
endforeach()
