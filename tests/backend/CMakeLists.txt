# Whole estimator runs on feature-level simulations (online time offset and extrinsics):
# Release suite only (see dkvins_test in cmake/DkvinsModule.cmake).
set(backend_e2e time_offset_test.cpp online_extrinsics_test.cpp rolling_shutter_test.cpp fisheye_whitening_test.cpp)
list(TRANSFORM backend_e2e PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
file(GLOB backend_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM backend_tests ${backend_e2e})
dkvins_test(backend SOURCES ${backend_tests} E2E_SOURCES ${backend_e2e}
            DEPS dkvins_backend dkvins_imu dkvins_sim dkvins_frontend dkvins_eval)
