# Exports (`demlab export`, src/interop) read back by LAMMPS (/usr/bin/lmp, skipped when absent)
# and by /usr/bin/python3 with h5py (tests/interop/check_exports.py), and the vtk export by VTK's
# own readers (tests/interop/check_vtk.py, python3-vtk9; skipped, exit 77, when absent).
include(${PROJECT_SOURCE_DIR}/bench/lammps/crosscheck_lib.cmake)   # run_child
demlab_add_test(interop_export SOURCES export_readback_test.cpp export_cli_test.cpp
                LIBS demlab_interop demlab_run demlab_lammps_crosscheck LABELS interop)
target_include_directories(interop_export PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(interop_export PRIVATE
  DEMLAB_TEST_CACHE="${CMAKE_BINARY_DIR}/test-cache" DEMLAB_CLI="$<TARGET_FILE:demlab>")
add_dependencies(interop_export demlab)

# The hand-made payloads (synthetic_payload.hpp) for check_vtk.py, which exports them with the CLI.
add_executable(interop_synthetic_payloads make_synthetic_payloads.cpp)
target_link_libraries(interop_synthetic_payloads PRIVATE demlab_store demlab_warnings)
add_dependencies(interop_synthetic_payloads demlab)
add_test(NAME interop_vtk_readback
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_vtk.py
                 --demlab $<TARGET_FILE:demlab>
                 --make-payloads $<TARGET_FILE:interop_synthetic_payloads>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/vtk_readback)
set_tests_properties(interop_vtk_readback PROPERTIES LABELS interop SKIP_RETURN_CODE 77
                     TIMEOUT 120)
