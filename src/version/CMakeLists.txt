# demlab_version: demlab::code_version(), regenerated from git at every build.
set(_out ${CMAKE_CURRENT_BINARY_DIR}/code_version.cpp)
set(_args -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DPROJECT_VERSION=${PROJECT_VERSION} -DOUT=${_out}
    -P ${PROJECT_SOURCE_DIR}/cmake/code_version.cmake)
execute_process(COMMAND ${CMAKE_COMMAND} ${_args})  # so that the source exists at configure time
add_custom_target(demlab_code_version COMMAND ${CMAKE_COMMAND} ${_args} BYPRODUCTS ${_out}
                  COMMENT "code version from git")
add_library(demlab_version STATIC ${_out})
add_dependencies(demlab_version demlab_code_version)
target_include_directories(demlab_version PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_version PRIVATE demlab_warnings)
