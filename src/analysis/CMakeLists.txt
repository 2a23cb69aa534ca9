add_library(demlab_analysis STATIC student_t.cpp moduli_fit.cpp gradient_model.cpp phase_fold.cpp incremental_moduli.cpp
            void_cells.cpp microbands.cpp shear_bands.cpp correlation.cpp rotations.cpp contact_count.cpp
            in_band_moduli.cpp)
target_include_directories(demlab_analysis PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(demlab_analysis PUBLIC Eigen3::Eigen PRIVATE demlab_warnings)
