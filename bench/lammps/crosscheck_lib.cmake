# The cross-check library, shared by bench/lammps (lammps_compare) and tests/crosscheck. tests/ is
# configured before bench/, so whichever comes first defines it (and bench may be switched off).
if(NOT TARGET demlab_lammps_crosscheck)
  set(_cc ${PROJECT_SOURCE_DIR}/bench/lammps)
  add_library(demlab_lammps_crosscheck STATIC ${_cc}/shear_scene.cpp ${_cc}/lammps_log.cpp
              ${_cc}/subprocess.cpp ${_cc}/two_disk.cpp)
  target_include_directories(demlab_lammps_crosscheck PUBLIC ${_cc})
  target_link_libraries(demlab_lammps_crosscheck PUBLIC demlab_assembly PRIVATE demlab_warnings)
endif()
