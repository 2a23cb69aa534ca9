demlab_add_test(dem_unit_tests SOURCES pair_kernel_test.cpp hat_sum_test.cpp LIBS demlab_dem LABELS unit)
