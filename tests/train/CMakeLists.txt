# End-to-end runs of the meshret program.
add_test(NAME meshret_help COMMAND meshret_cli --help)
set_tests_properties(meshret_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: meshret <command>")
add_test(NAME meshret_unknown_command COMMAND meshret_cli frobnicate)
set_tests_properties(meshret_unknown_command PROPERTIES WILL_FAIL TRUE)
add_test(NAME meshret_self_check COMMAND meshret_cli self-check)
set_tests_properties(meshret_self_check PROPERTIES PASS_REGULAR_EXPRESSION "self-check passed")
