file(GLOB io_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(io SOURCES ${io_sources} DEPS dkvins_core dkvins_camera opencv_core opencv_imgcodecs)
