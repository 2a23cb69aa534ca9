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

# Power loss (tests/service/powercut): an LD_PRELOAD shim records what each fsync/fdatasync of
# demlabd makes durable; the test rebuilds the disk at many cut points of a killed run and
# checks the catalog and the payloads there, and demlabd's recovery on some of them. The shim
# is plain C without the sanitizers: under ASan it is preloaded after ASan's runtime.
add_library(powercut_shim SHARED powercut/powercut_shim.c)
set_target_properties(powercut_shim PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(powercut_shim PRIVATE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${DEMLAB_WERROR}>:-Werror>)
target_link_libraries(powercut_shim PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
add_test(NAME service_powercut
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/powercut/powercut_test.py
                 --demlabd $<TARGET_FILE:demlabd> --shim $<TARGET_FILE:powercut_shim>)
set_tests_properties(service_powercut PROPERTIES LABELS service TIMEOUT 300)
