file(GLOB learned_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(learned SOURCES ${learned_tests} DEPS dkvins_learned opencv_imgcodecs)
