add_library(demlab_dem STATIC simulation.cpp forces.cpp neighbours.cpp observables.cpp
            checkpoint.cpp thread_team.cpp)
target_include_directories(demlab_dem PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_dem PUBLIC Threads::Threads PRIVATE demlab_warnings)
# sqrt without errno bookkeeping: the hot loop's square roots inline to one instruction. IEEE
# results are unchanged (no fast-math: no reassociation, no FMA contraction on x86-64 v1).
target_compile_options(demlab_dem PRIVATE -fno-math-errno)
