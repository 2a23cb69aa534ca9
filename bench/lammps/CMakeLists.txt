# demlab vs LAMMPS side by side (needs /usr/bin/lmp at run time only).
include(${CMAKE_CURRENT_SOURCE_DIR}/crosscheck_lib.cmake)
add_executable(lammps_compare compare.cpp)
target_include_directories(lammps_compare PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lammps_compare PRIVATE demlab_lammps_crosscheck demlab_run CLI11::CLI11 demlab_warnings)
