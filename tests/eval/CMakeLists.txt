file(GLOB eval_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(eval SOURCES ${eval_tests} DEPS dkvins_eval)
