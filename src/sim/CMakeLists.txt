file(GLOB sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(sim SOURCES ${sim_sources} DEPS dkvins_core dkvins_camera dkvins_io opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads)
