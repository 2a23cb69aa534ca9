# The HTTP contract (proto/openapi.yaml): against the router (every route documented, every
# documented path routed), as an OpenAPI 3.1 document (swagger-parser, ajv), and against the live
# daemon's answers to every operation, its error cases included. The npm packages are those of
# tests/contract/package-lock.json, installed by scripts/setup (npm ci).
add_test(NAME openapi_routes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/openapi_routes_check.py
                 ${PROJECT_SOURCE_DIR}/proto/openapi.yaml ${PROJECT_SOURCE_DIR}/server/api/router.cpp)
set_tests_properties(openapi_routes PROPERTIES LABELS unit)

# The include layering (src/ and client/ never include server/; no upward edge inside server/;
# SQLite only in server/catalog), read from the sources.
add_test(NAME layering
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering_check.py ${PROJECT_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS unit)

find_program(DEMLAB_NODE node REQUIRED)
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/@apidevtools/swagger-parser/package.json)
  message(WARNING "tests/contract/node_modules is missing: run scripts/setup (npm ci in "
                  "tests/contract); openapi_lint and openapi_live fail until then")
endif()
add_test(NAME openapi_lint
         COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/openapi_lint.mjs
                 ${PROJECT_SOURCE_DIR}/proto/openapi.yaml)
set_tests_properties(openapi_lint PROPERTIES LABELS unit TIMEOUT 60)

if(TARGET demlabd)
  # A real demlabd (real runner, pre-made 400-disk packing): ~4 s in Release, more under ASan.
  add_test(NAME openapi_live
           COMMAND ${DEMLAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/openapi_live.mjs $<TARGET_FILE:demlabd>
                   ${PROJECT_SOURCE_DIR}/proto/openapi.yaml
                   ${PROJECT_SOURCE_DIR}/tests/protocol/data/assemblies)
  set_tests_properties(openapi_live PROPERTIES LABELS service TIMEOUT 180)
endif()
