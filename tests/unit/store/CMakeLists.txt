demlab_add_test(demlab_store_tests
  SOURCES
    atomic_file_test.cpp
    checkpoint_file_test.cpp
    crash_test.cpp
    external_tools_test.cpp
    file_lock_test.cpp
    object_path_test.cpp
    payload_reader_test.cpp
    payload_writer_test.cpp
    store_concurrency_test.cpp
  LIBS demlab_store
  LABELS unit)
