add_library(demlab_protocol STATIC body_force_controller.cpp loading.cpp)
target_include_directories(demlab_protocol PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_protocol PUBLIC demlab_dem demlab_measure PRIVATE demlab_warnings)
