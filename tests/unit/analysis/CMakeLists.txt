demlab_add_test(analysis_unit_tests
  SOURCES test_student_t.cpp test_moduli_fit.cpp test_gradient_model.cpp test_phase_fold.cpp test_incremental_moduli.cpp
          test_void_cells.cpp test_microbands.cpp test_shear_bands.cpp test_local_response.cpp
          test_contact_count.cpp test_in_band_moduli.cpp
  LIBS demlab_analysis
  LABELS unit)
