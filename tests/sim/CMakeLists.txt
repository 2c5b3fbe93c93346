file(GLOB sim_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(sim SOURCES ${sim_tests} DEPS dkvins_sim dkvins_io)
