# Runtime of the exported TorchScript models (LibTorch). Torch headers stay inside the .cpp files
# (pimpl): the public headers use plain C++ / cv::Mat, so dependants compile without torch.
file(GLOB learned_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(learned SOURCES ${learned_sources} DEPS dkvins_core opencv_core)
target_link_libraries(dkvins_learned PRIVATE torch fmt::fmt)
# Last place searched for models: the build tree's models/ (written by the `models` target).
target_compile_definitions(dkvins_learned PRIVATE DKVINS_BUILD_MODEL_DIR="${PROJECT_BINARY_DIR}/models")
