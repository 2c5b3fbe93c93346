dkvins_test(core SOURCES lie_test.cpp config_test.cpp bounded_queue_test.cpp sample_stats_test.cpp option_fields_test.cpp DEPS dkvins_core)
