# Whole-pipeline runs (rendered and feature-level sequences, the real slice, loop closure):
# Release suite only (see dkvins_test in cmake/DkvinsModule.cmake).
set(pipeline_e2e vio_descriptor_test.cpp vio_feature_sim_test.cpp vio_image_sim_test.cpp vio_learned_test.cpp
    vio_loop_test.cpp vio_real_data_test.cpp vio_time_offset_real_test.cpp
    vio_msckf_test.cpp bag_run_test.cpp vio_dataset_layouts_test.cpp vio_recovery_test.cpp)
list(TRANSFORM pipeline_e2e PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
file(GLOB pipeline_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM pipeline_tests ${pipeline_e2e})
dkvins_test(pipeline SOURCES ${pipeline_tests} E2E_SOURCES ${pipeline_e2e} DEPS dkvins_pipeline dkvins_sim dkvins_eval dkvins_test_products)
