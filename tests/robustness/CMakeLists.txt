# Fault injection: damaged copies of a simulated sequence and of the real EuRoC slice, run
# through the real `dkvins` CLI (exit status, stderr) and checked against ground truth.
file(GLOB robustness_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(robustness SOURCES ${robustness_tests} ${CMAKE_CURRENT_SOURCE_DIR}/fault_injection.cpp
            DEPS dkvins_pipeline dkvins_sim dkvins_eval dkvins_io)
if(TARGET test_robustness AND TARGET dkvins)
  add_dependencies(test_robustness dkvins)  # the tests run the CLI binary
endif()
