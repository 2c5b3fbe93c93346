file(GLOB frontend_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(frontend SOURCES ${frontend_tests} DEPS dkvins_frontend dkvins_io dkvins_sim opencv_imgcodecs)
