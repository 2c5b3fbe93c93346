# The page (web/*.html|js|css) and the npm-vendored modules (web/node_modules, from `npm ci`) are
# embedded into the library by a generated .cpp (cmake/EmbedWebAssets.cmake, .incbin). The
# generator runs on every build and rewrites the .cpp only when a file changed; without
# node_modules the build still succeeds and the viewer says in one line what is missing.
set(web_dir ${PROJECT_SOURCE_DIR}/web)
set(web_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/web_assets_data.cpp)
add_custom_target(viewer_web_assets
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${web_dir} -DOUT=${web_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/EmbedWebAssets.cmake
  BYPRODUCTS ${web_cpp}
  COMMENT "Embedding the viewer page (web/)")
file(GLOB viewer_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(viewer SOURCES ${viewer_sources} ${web_cpp}
  DEPS dkvins_core dkvins_io dkvins_eval dkvins_pipeline PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
       opencv_core opencv_imgproc opencv_imgcodecs)
add_dependencies(dkvins_viewer viewer_web_assets)
