# Every registered scenario's smoke preset, run in-process with full output (scenario tier).
fb_add_test(test_scenarios_smoke LABELS scenario SOURCES test_smoke.cpp LIBS fb_scenarios)

# The command line itself: listing, showing, graph, a bad value refused before output, restart.
set(fb_cli $<TARGET_FILE:fluidbed>)
add_test(NAME cli_list COMMAND ${fb_cli} list)
set_tests_properties(cli_list PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "free-fall")
add_test(NAME cli_show COMMAND ${fb_cli} show free-fall)
set_tests_properties(cli_show PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "run.dt = 1e-04 \\[s\\]")
add_test(NAME cli_graph COMMAND ${fb_cli} graph free-fall)
set_tests_properties(cli_graph PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "digraph")
add_test(NAME cli_bad_value COMMAND ${fb_cli} run free-fall --set run.dt=5 --out cli_bad_value_run)
set_tests_properties(cli_bad_value PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "parameter 'run.dt' = '5' is invalid: allowed a real number in \\[1e-09, 0.01\\] s")
add_test(NAME cli_bad_value_wrote_nothing COMMAND ${CMAKE_COMMAND} -E rm -r cli_bad_value_run)
set_tests_properties(cli_bad_value_wrote_nothing PROPERTIES LABELS unit WILL_FAIL TRUE DEPENDS cli_bad_value)
add_test(NAME cli_run_restart COMMAND ${CMAKE_COMMAND} -DFB=${fb_cli} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_restart.cmake)
set_tests_properties(cli_run_restart PROPERTIES LABELS scenario)
add_test(NAME cli_prepare_cache COMMAND ${CMAKE_COMMAND} -DFB=${fb_cli} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_prepare_cache.cmake)
set_tests_properties(cli_prepare_cache PROPERTIES LABELS scenario)
add_test(NAME cli_prepare_reuse COMMAND ${CMAKE_COMMAND} -DFB=${fb_cli} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_prepare_reuse.cmake)
set_tests_properties(cli_prepare_reuse PROPERTIES LABELS scenario)
add_test(NAME cli_prepare_resume COMMAND ${CMAKE_COMMAND} -DFB=${fb_cli} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_prepare_resume.cmake)
set_tests_properties(cli_prepare_resume PROPERTIES LABELS scenario)
# graph shows the composition without making the initial state (no settling).
add_test(NAME cli_graph_no_prepare COMMAND ${fb_cli} graph geldart-b-bubble --preset smoke --set prepare.cache=none)
set_tests_properties(cli_graph_no_prepare PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "digraph"
  FAIL_REGULAR_EXPRESSION "prepare:")
add_test(NAME cli_sigint COMMAND ${CMAKE_COMMAND} -DFB=${fb_cli} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_sigint.cmake)
set_tests_properties(cli_sigint PROPERTIES LABELS scenario)
fb_use_test_cache()
