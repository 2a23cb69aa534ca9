# Exports (`demlab export`, src/interop) read back by LAMMPS (/usr/bin/lmp, skipped when absent)
# and by /usr/bin/python3 with h5py (tests/interop/check_exports.py).
include(${PROJECT_SOURCE_DIR}/bench/lammps/crosscheck_lib.cmake)   # run_child
demlab_add_test(interop_export SOURCES export_readback_test.cpp export_cli_test.cpp
                LIBS demlab_interop demlab_run demlab_lammps_crosscheck LABELS interop)
target_include_directories(interop_export PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(interop_export PRIVATE
  DEMLAB_TEST_CACHE="${CMAKE_BINARY_DIR}/test-cache" DEMLAB_CLI="$<TARGET_FILE:demlab>")
add_dependencies(interop_export demlab)
