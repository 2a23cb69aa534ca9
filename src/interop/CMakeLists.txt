# demlab_interop: exports of a payload to formats other tools read (LAMMPS dump, extended XYZ,
# XDMF sidecar, CSV, VTK XML PolyData). Reads through PayloadReader only; writes text files.
add_library(demlab_interop STATIC
  csv_export.cpp
  export.cpp
  extxyz_export.cpp
  lammps_dump_export.cpp
  snapshot.cpp
  text_number.cpp
  vtk_export.cpp
  xdmf_export.cpp
)
target_include_directories(demlab_interop PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_interop PUBLIC demlab_store PRIVATE demlab_warnings)
