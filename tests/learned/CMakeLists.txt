# Runtime tests (tiny analytic models, parity with Python) and the learned extractor/matchers
# on the real stereo pairs.
# Stereo runs of the learned front-ends on the real slice and on rendered depth: Release suite
# only (see dkvins_test in cmake/DkvinsModule.cmake).
set(learned_e2e stereo_real_test.cpp stereo_sim_depth_test.cpp)
list(TRANSFORM learned_e2e PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
file(GLOB learned_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM learned_tests ${learned_e2e})
dkvins_test(learned SOURCES ${learned_tests} E2E_SOURCES ${learned_e2e}
            DEPS dkvins_learned dkvins_frontend dkvins_io dkvins_sim opencv_imgcodecs)
