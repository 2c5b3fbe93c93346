file(GLOB viewer_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(viewer SOURCES ${viewer_tests} DEPS dkvins_viewer)

# The page in headless Chromium (node + playwright-core from web/node_modules), on the 3 s
# simulated scene the build makes (vocab_default). Skipped (exit 77, a SKIPPED line) without
# chromium or node_modules. viewer.page_live writes the run that viewer.page_offline views.
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE)
  set(page_args $<TARGET_FILE:dkvins> ${PROJECT_BINARY_DIR}/vocab/sim_scene
      ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml ${PROJECT_BINARY_DIR}/tests/viewer/page)
  foreach(mode live offline)
    add_test(NAME viewer.page_${mode}
             COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/page_test.mjs ${mode} ${page_args})
    set_tests_properties(viewer.page_${mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS "viewer;browser")
  endforeach()
  set_tests_properties(viewer.page_live PROPERTIES FIXTURES_SETUP viewer_live_run)
  set_tests_properties(viewer.page_offline PROPERTIES FIXTURES_REQUIRED viewer_live_run)
else()
  message(STATUS "dkvins: node not found: the viewer page tests (viewer.page_*) are not registered")
endif()
