find_package(GTest REQUIRED)
include(GoogleTest)

# demlab_add_test(NAME SOURCES a.cpp b.cpp LIBS x y LABELS unit)
# TIMEOUT (seconds) overrides ctest's --timeout default (900 in scripts/test) for a test known to
# be long under the sanitizers.
function(demlab_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} demlab_warnings GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE DEMLAB_SOURCE_DIR="${DEMLAB_SOURCE_DIR}")
  set(_props LABELS "${T_LABELS}")
  if(T_TIMEOUT)
    list(APPEND _props TIMEOUT ${T_TIMEOUT})
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES ${_props})
endfunction()

file(GLOB _test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/unit/* ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(d ${_test_dirs})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
