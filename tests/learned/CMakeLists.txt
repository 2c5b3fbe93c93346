# Runtime tests (tiny analytic models, parity with Python) and the learned extractor/matchers
# on the real stereo pairs.
file(GLOB learned_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(learned SOURCES ${learned_tests} DEPS dkvins_learned dkvins_frontend dkvins_io dkvins_sim opencv_imgcodecs)
