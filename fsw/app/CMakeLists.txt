# FSW host app per variant: the codec library (messages and the parameter table; shared with the sim's
# in-process link, the replay tool and the PIL image) and the LCM node.
foreach(variant IN LISTS ADCS_VARIANTS)
  add_library(adcs_fsw_app_${variant} STATIC adcs_app_codec.c adcs_app_table.c)
  target_include_directories(adcs_fsw_app_${variant} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(adcs_fsw_app_${variant} PUBLIC adcs_fsw_${variant} adcs_lcmtypes_c PRIVATE adcs_fsw_warnings)
  target_compile_options(adcs_fsw_app_${variant} PRIVATE -ffp-contract=off)

  add_executable(adcs_fsw_node_${variant} adcs_fsw_node.c)
  target_link_libraries(adcs_fsw_node_${variant} PRIVATE adcs_fsw_app_${variant} adcs_fsw_warnings)
endforeach()

# Replay of a recorded log through the in-process core, diffed against the recorded outputs.
foreach(variant IN LISTS ADCS_VARIANTS)
  add_executable(adcs_replay_${variant} adcs_replay.c)
  target_link_libraries(adcs_replay_${variant} PRIVATE adcs_fsw_app_${variant} adcs_fsw_warnings)
endforeach()
