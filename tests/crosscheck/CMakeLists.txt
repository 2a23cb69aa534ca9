# demlab vs LAMMPS (/usr/bin/lmp, Debian package lammps); skipped when LAMMPS is absent.
include(${PROJECT_SOURCE_DIR}/bench/lammps/crosscheck_lib.cmake)
demlab_add_test(crosscheck_lammps SOURCES crosscheck_test.cpp LIBS demlab_lammps_crosscheck
                LABELS crosscheck)
target_include_directories(crosscheck_lammps PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(crosscheck_lammps PRIVATE DEMLAB_TEST_CACHE="${CMAKE_BINARY_DIR}/test-cache")
