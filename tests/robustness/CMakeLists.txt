# Fault injection: damaged copies of a simulated sequence and of the real EuRoC slice, run
# through the real `dkvins` CLI (exit status, stderr) and checked against ground truth.
# *_e2e_test.cpp: estimator behaviour on undamaged data (Release suite only, label e2e).
file(GLOB robustness_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
file(GLOB robustness_e2e CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_e2e_test.cpp)
list(REMOVE_ITEM robustness_tests ${robustness_e2e})
set(robustness_support ${CMAKE_CURRENT_SOURCE_DIR}/fault_injection.cpp)
dkvins_test(robustness SOURCES ${robustness_tests} ${robustness_support}
            E2E_SOURCES ${robustness_e2e} ${robustness_support}
            DEPS dkvins_pipeline dkvins_sim dkvins_eval dkvins_io)
foreach(t test_robustness test_robustness_e2e)
  if(TARGET ${t} AND TARGET dkvins)
    add_dependencies(${t} dkvins)  # the tests run the CLI binary
  endif()
endforeach()
