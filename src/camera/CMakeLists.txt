file(GLOB camera_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(camera SOURCES ${camera_sources} DEPS dkvins_core)
