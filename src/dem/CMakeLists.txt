add_library(demlab_dem STATIC simulation.cpp forces.cpp neighbours.cpp observables.cpp
            checkpoint.cpp thread_team.cpp pair_kernel.cpp pair_kernel_generic.cpp)
target_include_directories(demlab_dem PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_dem PUBLIC Threads::Threads PRIVATE demlab_warnings)
# sqrt without errno bookkeeping: the hot loop's square roots inline to one instruction. No
# fast-math and no FMA contraction: IEEE results, the same bits from every kernel below.
target_compile_options(demlab_dem PRIVATE -fno-math-errno -ffp-contract=off)

# The pair kernel's loop is if-converted (branch-free selects) only when the compiler may assume
# that comparisons do not trap; values are unchanged (no reassociation, no contraction), and
# nothing in demlab reads the floating-point exception flags.
# -O3 in every build type: GCC 12 vectorises these loops only at -O3, and the sanitizer build
# that the tests run (-O2) spends most of its time in them.
set_source_files_properties(pair_kernel_generic.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-trapping-math")

# The pair kernel once more for AVX2 and for AVX-512, chosen at run time (pair_kernel.cpp), so a
# portable build still uses the vector units of the machine it runs on. Not with DEMLAB_NATIVE,
# where the generic kernel is already compiled for this machine.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND NOT DEMLAB_NATIVE)
  target_sources(demlab_dem PRIVATE pair_kernel_avx2.cpp pair_kernel_avx512.cpp)
  set_source_files_properties(pair_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-O3;-mavx2;-fno-trapping-math")
  set_source_files_properties(pair_kernel_avx512.cpp PROPERTIES COMPILE_OPTIONS
                              "-O3;-mavx512f;-mavx512dq;-mavx512vl;-mprefer-vector-width=512;-fno-trapping-math")
  target_compile_definitions(demlab_dem PRIVATE DEMLAB_X86_KERNELS=1)
else()
  target_compile_definitions(demlab_dem PRIVATE DEMLAB_X86_KERNELS=0)
endif()
