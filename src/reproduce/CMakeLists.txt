# demlab_reproduce: `demlab reproduce` as a library: the plan of jobs per scale, the runner pool,
# the measurements, the comparison with the paper, CSV, figures and the Markdown report.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/reproduction_figures.py DEMLAB_FIGURES_SCRIPT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS reproduction_figures.py)
configure_file(figures_script.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/reproduce/figures_script.hpp @ONLY)

add_library(demlab_reproduce STATIC scale.cpp plan.cpp pool.cpp payload_data.cpp measurements.cpp
            measure_series_ii.cpp measure_small_strain.cpp measure_series_iii.cpp measure_series_iii_local.cpp campaign_analysis.cpp
            measure_series_i.cpp measure_comparison.cpp measure_series_iv.cpp measure_band_model.cpp void_data.cpp band_data.cpp claims.cpp claim_rows.cpp claims_moduli.cpp claims_series_ii_iii.cpp claims_series_i.cpp csv_tables.cpp figures.cpp report.cpp reproduce.cpp)
target_include_directories(demlab_reproduce PUBLIC ${PROJECT_SOURCE_DIR}/src
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(demlab_reproduce PUBLIC demlab_run demlab_analysis demlab_spec demlab_store
                      nlohmann_json::nlohmann_json PRIVATE demlab_warnings)
