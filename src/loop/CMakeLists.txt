file(GLOB loop_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# dkvins_backend: the pose graph (wip/loop) uses the back end's pose manifold.
dkvins_module(loop SOURCES ${loop_sources}
  DEPS dkvins_core dkvins_camera dkvins_frontend dkvins_backend Ceres::ceres Threads::Threads
       opencv_core opencv_imgproc opencv_features2d opencv_calib3d)
