set(_cache ${CMAKE_BINARY_DIR}/test-cache)
# rate_convergence runs twenty-one 1,000-disk runs to 2 % (Series I, II and III; ~12 min under
# the sanitizers on this machine, against ctest's default limit of 15): it gets 30.
foreach(t series_runs resume series_iv_increment objectivity stress_uniformity accuracy void_cells
          example_payloads generated_packings series_plans progress
          rate_convergence slice_profiles refused_input)
  set(_timeout "")
  set(_labels protocol)
  if(t STREQUAL "rate_convergence")
    set(_timeout TIMEOUT 1800)
    set(_labels protocol_slow)  # ctest -L matches a regex: -L protocol and -L slow both take it
  endif()
  demlab_add_test(protocol_${t} SOURCES ${t}_test.cpp LIBS demlab_run LABELS ${_labels} ${_timeout})
  target_include_directories(protocol_${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(protocol_${t} PRIVATE DEMLAB_TEST_CACHE="${_cache}"
                                                  DEMLAB_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
endforeach()

# The 400-disk packings of seeds 1, 2 and 4 (the series_II example's material) and the 1,000-disk
# ones of seeds 1-3 (the default material, for the rate-convergence test) come pre-made:
# generating them is most of the stress-uniformity tests' time under the sanitizers (~80 s of
# ~110 s each), and every protocol test reads seed 1's. They are the generator's own cache files
# (keyed by its parameters and cache version); if the generator changes, the keys change and the
# tests regenerate, slower but correct.
file(COPY ${CMAKE_CURRENT_SOURCE_DIR}/data/assemblies DESTINATION ${_cache})
