# demlab_store: HDF5 payload writer/reader (C API only, serialised by one process-wide lock),
# atomic file writes, the framed checkpoint file and lock files.
add_library(demlab_store STATIC
  atomic_file.cpp
  checkpoint_file.cpp
  fault_injection.cpp
  file_lock.cpp
  hdf5_attributes.cpp
  hdf5_file.cpp
  hdf5_handle.cpp
  journal_driver.cpp
  object_path.cpp
  payload_reader.cpp
  payload_writer.cpp
)
target_include_directories(demlab_store PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_store
  PUBLIC hdf5::hdf5 nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE demlab_warnings)
