# The HTTP contract (proto/openapi.yaml) against the router: every route documented, every
# documented path routed, and the YAML free of flow-mapping accidents.
add_test(NAME openapi_routes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/openapi_routes_check.py
                 ${PROJECT_SOURCE_DIR}/proto/openapi.yaml ${PROJECT_SOURCE_DIR}/server/api/router.cpp)
set_tests_properties(openapi_routes PROPERTIES LABELS unit)
