# Hard cases (issue 7): extreme but allowed parameters run stably with their accuracy asserted,
# or are refused before running with the parameter named.
set(_cache ${CMAKE_BINARY_DIR}/test-cache)
foreach(t refusal contact_extremes large_strain sinusoid_extremes packing_extremes)
  demlab_add_test(stability_${t} SOURCES ${t}_test.cpp LIBS demlab_run LABELS stability)
  target_include_directories(stability_${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(stability_${t} PRIVATE DEMLAB_TEST_CACHE="${_cache}")
endforeach()
