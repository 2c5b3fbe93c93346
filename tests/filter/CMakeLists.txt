# Whole runs (12 s with online calibration, the 20-run Monte-Carlo NEES): Release suite only (dkvins_test, cmake/DkvinsModule.cmake).
set(filter_e2e msckf_calibration_test.cpp msckf_consistency_test.cpp msckf_rolling_shutter_test.cpp
    state_covariance_consistency_test.cpp)
list(TRANSFORM filter_e2e PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
file(GLOB filter_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM filter_tests ${filter_e2e})
dkvins_test(filter SOURCES ${filter_tests} E2E_SOURCES ${filter_e2e} DEPS dkvins_filter dkvins_sim dkvins_eval dkvins_frontend)
