# demlab: the command-line client (synchronous Beast; its only Beast TU is cli/http_client.cpp).
add_executable(demlab cli/main.cpp cli/job_commands.cpp cli/run_command.cpp cli/http_client.cpp cli/fetch.cpp cli/export_command.cpp cli/analyze.cpp cli/analyze_voids.cpp cli/analyze_bands.cpp
               cli/reproduce_command.cpp cli/suggest.cpp)
target_include_directories(demlab PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The client depends on src/ only (never on server/): demlab_job (the spec gateway and the run
# files of `demlab run`), demlab_interop (`demlab export`), demlab_analysis (`demlab analyze`),
# demlab_reproduce (`demlab reproduce`).
target_link_libraries(demlab PRIVATE demlab_job demlab_interop demlab_analysis demlab_reproduce
                      demlab_version
                      CLI11::CLI11 OpenSSL::SSL OpenSSL::Crypto
                      Boost::headers demlab_warnings)

install(TARGETS demlab RUNTIME DESTINATION bin)
install(FILES completion/demlab.bash DESTINATION share/bash-completion/completions
        RENAME demlab)
