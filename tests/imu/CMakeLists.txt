file(GLOB imu_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(imu SOURCES ${imu_tests} DEPS dkvins_imu)
