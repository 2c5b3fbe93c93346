file(GLOB filter_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(filter SOURCES ${filter_sources} DEPS dkvins_core dkvins_camera dkvins_imu dkvins_backend)
