# demlab_spec: the experiment contract in C++ (schemas embedded, validation, canonical form, hash).

# Embed proto/schemas/*.schema.json into a generated .cpp so binaries need no source tree at run
# time. Re-configures (and so re-embeds) whenever a schema changes.
set(_schema_names experiment campaign job problem)
set(DEMLAB_EMBEDDED_SCHEMAS "")
foreach(name ${_schema_names})
  set(_file ${DEMLAB_PROTO_DIR}/schemas/${name}.schema.json)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_file})
  file(READ ${_file} _text)
  string(APPEND DEMLAB_EMBEDDED_SCHEMAS
         "    {\"${name}\", R\"demlab_schema(${_text})demlab_schema\"},\n")
endforeach()
configure_file(schemas_embedded.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/schemas_embedded.cpp @ONLY)

add_library(demlab_spec STATIC
  ${CMAKE_CURRENT_BINARY_DIR}/schemas_embedded.cpp
  schemas.cpp
  sha256.cpp
  codes.cpp
  series.cpp
  problem.cpp
  schema_walk.cpp
  pattern.cpp
  validate.cpp
  valijson_check.cpp
  canonical.cpp
  campaign.cpp
  experiment_spec.cpp
  job_estimate.cpp
)
target_include_directories(demlab_spec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
# GCC 12 false positives in system headers, kept out of the other files: -Wrestrict inside
# valijson's json_pointer (std::string::replace inlined), and -Wmaybe-uninitialized inside
# <regex> (std::function in the NFA) under the sanitizers. Only these two files include them.
set_source_files_properties(valijson_check.cpp PROPERTIES COMPILE_OPTIONS
                            "-Wno-restrict;-Wno-maybe-uninitialized")
set_source_files_properties(pattern.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
target_link_libraries(demlab_spec PUBLIC nlohmann_json::nlohmann_json PRIVATE valijson demlab_warnings)
