# The wire contract: schemas and examples are data; C++ code that embeds them lives in src/spec.
set(DEMLAB_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "proto/ directory")
