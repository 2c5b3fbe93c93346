file(GLOB loop_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(loop SOURCES ${loop_sources}
  DEPS dkvins_core dkvins_camera dkvins_frontend Ceres::ceres Threads::Threads
       opencv_core opencv_imgproc opencv_features2d opencv_calib3d)
