file(GLOB filter_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(filter SOURCES ${filter_tests} DEPS dkvins_filter dkvins_sim)
