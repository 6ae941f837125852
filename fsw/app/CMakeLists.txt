# FSW host app per variant: the codec library (messages and the parameter table; shared with the sim's
# in-process link, the replay tool and the PIL image) and the LCM node.
foreach(variant IN LISTS ADCS_VARIANTS)
  add_library(adcs_fsw_app_${variant} STATIC adcs_app_codec.c adcs_app_table.c adcs_app_opt.c)
  target_include_directories(adcs_fsw_app_${variant} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(adcs_fsw_app_${variant} PUBLIC adcs_fsw_${variant} adcs_lcmtypes_c PRIVATE adcs_fsw_warnings)
  target_compile_options(adcs_fsw_app_${variant} PRIVATE -ffp-contract=off)

  add_executable(adcs_fsw_node_${variant} adcs_fsw_node.c)
  target_link_libraries(adcs_fsw_node_${variant} PRIVATE adcs_fsw_app_${variant} adcs_fsw_warnings)
endforeach()

# Replay of a recorded log through the in-process core, diffed against the recorded outputs.
foreach(variant IN LISTS ADCS_VARIANTS)
  add_executable(adcs_replay_${variant} adcs_replay.c adcs_app_replay.c)
  target_link_libraries(adcs_replay_${variant} PRIVATE adcs_fsw_app_${variant} adcs_fsw_warnings)
endforeach()

# Signal-range probe (docs/fixed-point.md, measured ranges): host only. It replays a recorded run through a
# second build of the f64 core with ADCS_RANGE_PROBE defined, whose hooks (adcs_range_probe.h) report the
# intermediates the state does not keep; the flight libraries above are built without it (the hooks expand to
# nothing there). The codec and table sources are compiled once more against that core.
if("f64" IN_LIST ADCS_VARIANTS)
  adcs_variant_define(f64 probe_def)
  add_library(adcs_fsw_probe_f64 STATIC ${ADCS_FSW_SOURCES})
  target_include_directories(adcs_fsw_probe_f64 PUBLIC ${CMAKE_SOURCE_DIR}/fsw/inc ${CMAKE_SOURCE_DIR}/fsw/cfg)
  target_compile_definitions(adcs_fsw_probe_f64 PUBLIC ${probe_def} ADCS_RANGE_PROBE)
  target_compile_options(adcs_fsw_probe_f64 PRIVATE -ffp-contract=off -fno-math-errno)
  target_link_libraries(adcs_fsw_probe_f64 PRIVATE adcs_fsw_warnings PUBLIC adcs_table m)
  add_executable(adcs_range_probe adcs_range_probe.c adcs_app_replay.c adcs_app_codec.c adcs_app_table.c)
  target_include_directories(adcs_range_probe PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(adcs_range_probe PRIVATE -ffp-contract=off)
  target_link_libraries(adcs_range_probe PRIVATE adcs_fsw_probe_f64 adcs_lcmtypes_c adcs_fsw_warnings)
endif()
