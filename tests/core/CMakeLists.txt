dkvins_test(core SOURCES lie_test.cpp config_test.cpp bounded_queue_test.cpp DEPS dkvins_core)
target_sources(test_core PRIVATE option_fields_test.cpp)
