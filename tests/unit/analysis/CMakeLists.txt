demlab_add_test(analysis_unit_tests
  SOURCES test_student_t.cpp test_moduli_fit.cpp test_gradient_model.cpp
  LIBS demlab_analysis
  LABELS unit)
