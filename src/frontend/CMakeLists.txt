file(GLOB frontend_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(frontend SOURCES ${frontend_sources} DEPS dkvins_core dkvins_camera dkvins_learned opencv_core opencv_imgproc opencv_features2d opencv_video opencv_calib3d)
