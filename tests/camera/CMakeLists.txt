file(GLOB camera_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(camera SOURCES ${camera_tests} DEPS dkvins_camera opencv_core opencv_calib3d)
