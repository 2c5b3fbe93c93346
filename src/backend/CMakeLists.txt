file(GLOB backend_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(backend SOURCES ${backend_sources} DEPS dkvins_core dkvins_camera dkvins_imu Ceres::ceres opencv_core opencv_calib3d)
