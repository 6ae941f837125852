# Static analysis is a test: cppcheck + MISRA addon over the flight code, every deviation an inline suppression
# counted in docs/deviations.md; lizard complexity and function length of the flight code.
add_test(NAME static_cppcheck COMMAND ${CMAKE_SOURCE_DIR}/tools/static_check)
set_tests_properties(static_cppcheck PROPERTIES LABELS "static;REQ:FSW-STD-01")
add_test(NAME static_complexity COMMAND ${CMAKE_SOURCE_DIR}/tools/complexity)
set_tests_properties(static_complexity PROPERTIES LABELS "static;REQ:FSW-STD-02")
