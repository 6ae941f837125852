# Static analysis is a test: cppcheck + MISRA addon over fsw/, zero unexplained findings.
add_test(NAME static_cppcheck COMMAND ${CMAKE_SOURCE_DIR}/tools/static_check)
set_tests_properties(static_cppcheck PROPERTIES LABELS "static;REQ:MIS-CODE-01")
