# demlab_job: what the CLI (`demlab run`) and demlabd share about a job: the spec gateway and the
# run files a cluster node writes. Depends on src/ only (spec, run).
add_library(demlab_job STATIC spec_gateway.cpp run_files.cpp)
target_include_directories(demlab_job PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_job PUBLIC demlab_spec demlab_run nlohmann_json::nlohmann_json
                      PRIVATE demlab_warnings)
