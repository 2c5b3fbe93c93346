file(GLOB pipeline_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(pipeline SOURCES ${pipeline_sources} DEPS dkvins_core dkvins_camera dkvins_imu dkvins_io dkvins_frontend dkvins_backend dkvins_filter dkvins_loop dkvins_map nlohmann_json::nlohmann_json)
