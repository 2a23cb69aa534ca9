# `demlab reproduce --scale tiny` end to end (runs ~a dozen 150-disk jobs).
demlab_add_test(reproduce_tiny SOURCES reproduce_tiny_test.cpp LIBS demlab_reproduce LABELS reproduce)
target_compile_definitions(reproduce_tiny PRIVATE DEMLAB_TEST_CACHE="${CMAKE_BINARY_DIR}/test-cache"
                           DEMLAB_CLI="$<TARGET_FILE:demlab>")
add_dependencies(reproduce_tiny demlab)   # the test runs `demlab analyze` on the payloads
# Series II's modulus over strain windows, on synthetic curves (no runs).
demlab_add_test(reproduce_modulus_windows SOURCES modulus_windows_test.cpp LIBS demlab_reproduce
                LABELS reproduce_unit)  # -L unit and -L reproduce both match
# G^ep,+ against Series II's slope at each γo, on synthetic curves (no runs).
demlab_add_test(reproduce_loading_modulus SOURCES loading_modulus_test.cpp LIBS demlab_reproduce
                LABELS reproduce_unit)  # -L unit and -L reproduce both match
# Series III's rotation and spin statistics leave rattlers out (synthetic snapshots, no runs).
demlab_add_test(reproduce_rotations SOURCES rotations_test.cpp LIBS demlab_reproduce
                LABELS reproduce_unit)
# The looped contours, γ' and the initial stiffness, Series I's softening and the 1D band model
# with a campaign's moduli, on synthetic data (no runs).
demlab_add_test(reproduce_paper_rows SOURCES paper_rows_test.cpp LIBS demlab_reproduce
                LABELS reproduce_unit)
