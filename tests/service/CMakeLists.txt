# Service tests (label "service"): unit tests of the daemon's parts without sockets, and
# integration tests that spawn the real demlabd on 127.0.0.1 with --port 0 and temp data dirs.
if(NOT TARGET demlabd)
  return()
endif()
demlab_add_test(service_unit_tests
  SOURCES unit_catalog_test.cpp unit_router_test.cpp unit_pieces_test.cpp unit_ops_test.cpp
          unit_slurm_test.cpp
  LIBS demlab_server_core
  LABELS service)
demlab_add_test(service_integration_tests
  SOURCES harness.cpp integration_core_test.cpp integration_robustness_test.cpp
          integration_ops_test.cpp integration_storm_test.cpp
          integration_cache_test.cpp integration_tls_test.cpp
  LIBS demlab_server_core
  LABELS service)
target_compile_definitions(service_integration_tests PRIVATE
  DEMLABD_PATH="$<TARGET_FILE:demlabd>" DEMLAB_CLI_PATH="$<TARGET_FILE:demlab>"
  DEMLAB_TEST_CACHE="${CMAKE_BINARY_DIR}/test-cache/service")
add_dependencies(service_integration_tests demlabd demlab)
