add_library(demlab_dem STATIC simulation.cpp forces.cpp neighbours.cpp observables.cpp
            checkpoint.cpp thread_team.cpp)
target_include_directories(demlab_dem PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_dem PUBLIC Threads::Threads PRIVATE demlab_warnings)
