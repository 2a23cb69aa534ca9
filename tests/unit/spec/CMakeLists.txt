demlab_add_test(spec_unit_tests
  SOURCES test_sha256.cpp test_examples.cpp test_validate.cpp test_canonical.cpp
          test_campaign.cpp test_experiment_spec.cpp test_codes.cpp test_schemas.cpp
  LIBS demlab_spec
  LABELS unit)
