# Runtime of the exported TorchScript models. LibTorch is not linked into dkvins: it lives in a
# plugin, libdkvins_torch.so (plugin/torch_plugin.cpp, the only file that includes torch headers),
# which TorchModel loads with dlopen on first use (learned/torch_plugin.h says why).
dkvins_module(learned SOURCES host_tensor.cpp keypoint_model.cpp lightglue_model.cpp omp_wait.cpp torch_model.cpp
              DEPS dkvins_core opencv_core)
target_link_libraries(dkvins_learned PRIVATE fmt::fmt ${CMAKE_DL_LIBS})
# Last place searched for models: the build tree's models/ (written by the `models` target).
target_compile_definitions(dkvins_learned PRIVATE DKVINS_BUILD_MODEL_DIR="${PROJECT_BINARY_DIR}/models")
if(DKVINS_WITH_TORCH)
  add_library(dkvins_torch MODULE plugin/torch_plugin.cpp)
  target_include_directories(dkvins_torch PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(dkvins_torch PRIVATE torch fmt::fmt)
  target_compile_options(dkvins_torch PRIVATE ${DKVINS_WARNINGS})
  dkvins_sanitize(dkvins_torch learned)
  set_target_properties(dkvins_torch PROPERTIES PREFIX lib LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  # Last place searched for the plugin: the build tree. Whatever links the learned runtime gets it built.
  target_compile_definitions(dkvins_learned PRIVATE DKVINS_TORCH_PLUGIN_PATH="$<TARGET_FILE:dkvins_torch>")
  add_dependencies(dkvins_learned dkvins_torch)
else()
  target_compile_definitions(dkvins_learned PRIVATE DKVINS_TORCH_PLUGIN_PATH="")
endif()
