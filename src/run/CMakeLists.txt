add_library(demlab_run STATIC runner.cpp run_start.cpp experiment_run.cpp checkpoint_state.cpp test_setup.cpp series_iv_prefix.cpp
            assembly_source.cpp assembly_cache.cpp imported_assembly.cpp recorder.cpp accuracy.cpp
            void_cell_recorder.cpp)
target_include_directories(demlab_run PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_run PUBLIC demlab_spec demlab_assembly demlab_protocol demlab_measure
                      demlab_store nlohmann_json::nlohmann_json PRIVATE demlab_analysis demlab_version demlab_warnings)
