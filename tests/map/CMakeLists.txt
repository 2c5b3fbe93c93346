file(GLOB map_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(map SOURCES ${map_tests} DEPS dkvins_map opencv_imgcodecs)
