# dkvins_map: Gaussian-splat map from keyframes (issue 21). OpenCV only for the stereo seeding
# (rectification, SGBM) and image conversion; the rasterizer and optimizer use plain arrays.
file(GLOB map_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(map SOURCES ${map_sources}
              DEPS dkvins_core dkvins_camera opencv_core opencv_imgproc opencv_calib3d Threads::Threads)
