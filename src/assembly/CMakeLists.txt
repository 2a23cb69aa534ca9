add_library(demlab_assembly STATIC size_distribution.cpp generator.cpp fire.cpp io.cpp)
target_include_directories(demlab_assembly PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_assembly PUBLIC demlab_dem PRIVATE demlab_warnings)
