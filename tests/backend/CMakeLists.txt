file(GLOB backend_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(backend SOURCES ${backend_tests} DEPS dkvins_backend dkvins_imu dkvins_sim dkvins_frontend dkvins_eval)
