# bash completion (client/completion/demlab.bash) against the CLI's own --help.
add_test(NAME cli_bash_completion
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/completion_check.sh
                 ${PROJECT_SOURCE_DIR}/client/completion/demlab.bash $<TARGET_FILE:demlab>)
set_tests_properties(cli_bash_completion PROPERTIES LABELS cli TIMEOUT 60)
