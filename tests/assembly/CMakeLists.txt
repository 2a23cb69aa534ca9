demlab_add_test(assembly_tests SOURCES assembly_test.cpp fire_test.cpp LIBS demlab_assembly LABELS physics)
target_include_directories(assembly_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(assembly_tests PRIVATE DEMLAB_TEST_CACHE="${CMAKE_BINARY_DIR}/test-cache")
