# End-to-end tests over LCM (pytest), inside a private network namespace (tools/netns-run): each test
# also has its own port, so they are parallel-safe and need no default route.
add_test(NAME integration_lockstep
  COMMAND ${CMAKE_SOURCE_DIR}/tools/netns-run ${CMAKE_SOURCE_DIR}/.venv/bin/python -m pytest -q -p no:cacheprovider
          ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(integration_lockstep PROPERTIES LABELS "integration;pytest" TIMEOUT 1500
  ENVIRONMENT "ADCS_BUILD_DIR=${CMAKE_BINARY_DIR};PYTEST_ADDOPTS=--rootdir=${CMAKE_SOURCE_DIR} --junitxml=${ADCS_JUNIT_DIR}/pytest/integration_lockstep.xml")

# Closed-loop throughput figures (printed, not asserted): in-process and over LCM, and the same-run ratios against
# the tree before one-message-per-step lockstep and the batched event log (ICD 2, docs/architecture.md), built from
# the clone's history by the bench itself.
set(ADCS_BENCH_BASELINE_REV 8171644df2175903d8d2de61d5941aaeb3569458)
# Five rounds: their median moves less with the machine's load than that of three (about 15 s a round).
add_test(NAME bench_closed_loop
  COMMAND ${CMAKE_SOURCE_DIR}/tools/bench_loop --repeat 5 --baseline-rev ${ADCS_BENCH_BASELINE_REV} ${CMAKE_BINARY_DIR})
# Alone on the machine (RUN_SERIAL): its figures are throughput of both CPUs (the log's writer thread takes the
# second), which another test running beside it would take.
set_tests_properties(bench_closed_loop PROPERTIES LABELS "bench" TIMEOUT 600 RUN_SERIAL TRUE)

# Monte Carlo throughput (printed, not asserted but for the equality of the rows): a short campaign on Dask and on a
# plain process pool in the same run, the Dask overhead between them. The 1000-case figure: tools/bench_mc (on demand).
add_test(NAME bench_monte_carlo COMMAND ${CMAKE_SOURCE_DIR}/tools/bench_mc 40 ${CMAKE_BINARY_DIR})
set_tests_properties(bench_monte_carlo PROPERTIES LABELS "bench;REQ:MC-02" TIMEOUT 600 RUN_SERIAL TRUE)  # 2 workers: alone too
