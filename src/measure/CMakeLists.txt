add_library(demlab_measure STATIC profiles.cpp)
target_include_directories(demlab_measure PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_measure PUBLIC demlab_dem PRIVATE demlab_warnings)
