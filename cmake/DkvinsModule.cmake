# dkvins_module(NAME SOURCES a.cpp b.cpp DEPS dkvins_core Eigen3::Eigen ...)
# Creates library target dkvins_NAME; headers are included as "NAME/file.h" from src/.
function(dkvins_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  if(NOT M_SOURCES)
    message(STATUS "dkvins: module ${name} has no sources yet, skipped")
    return()
  endif()
  add_library(dkvins_${name} STATIC ${M_SOURCES})
  target_include_directories(dkvins_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(dkvins_${name} PUBLIC ${M_DEPS})
  target_compile_options(dkvins_${name} PRIVATE ${DKVINS_WARNINGS})
endfunction()

# dkvins_test(NAME SOURCES t.cpp DEPS dkvins_x ...)
# A GoogleTest executable; tests find ../shared through DKVINS_SOURCE_DIR.
function(dkvins_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  if(NOT T_SOURCES)
    return()
  endif()
  add_executable(test_${name} ${T_SOURCES})
  target_link_libraries(test_${name} PRIVATE ${T_DEPS} dkvins_test_support GTest::gtest GTest::gtest_main)
  target_compile_options(test_${name} PRIVATE ${DKVINS_WARNINGS})
  gtest_discover_tests(test_${name}
    DISCOVERY_TIMEOUT 120
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
    # One entry only: a ';' would split gtest_discover_tests' property list. The binary dir is
    # compiled into the test support library (DKVINS_DEFAULT_BINARY_DIR).
    PROPERTIES ENVIRONMENT "DKVINS_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()
