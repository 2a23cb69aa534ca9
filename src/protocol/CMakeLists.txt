add_library(demlab_protocol STATIC
  body_force_controller.cpp
  loading.cpp
  series.cpp
  series_uniform.cpp
  series_iii.cpp
  series_iv.cpp)
target_include_directories(demlab_protocol PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_protocol PUBLIC demlab_spec demlab_dem demlab_measure PRIVATE demlab_warnings)
