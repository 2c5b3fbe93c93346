file(GLOB pipeline_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(pipeline SOURCES ${pipeline_tests} DEPS dkvins_pipeline dkvins_sim)
