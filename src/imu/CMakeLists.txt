file(GLOB imu_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(imu SOURCES ${imu_sources} DEPS dkvins_core)
