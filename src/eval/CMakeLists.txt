file(GLOB eval_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(eval SOURCES ${eval_sources} DEPS dkvins_core dkvins_io opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
