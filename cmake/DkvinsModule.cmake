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
  dkvins_sanitize(dkvins_${name} ${name})
endfunction()

# dkvins_sanitized(OUT NAME): OUT is TRUE when NAME (a module, "apps" or "tests") is instrumented
# in this build (DKVINS_SANITIZE with NAME in DKVINS_SANITIZE_MODULES, top-level CMakeLists.txt).
function(dkvins_sanitized out name)
  set(${out} FALSE PARENT_SCOPE)
  if(DKVINS_SANITIZE AND name IN_LIST DKVINS_SANITIZE_MODULES)
    set(${out} TRUE PARENT_SCOPE)
  endif()
endfunction()

# dkvins_sanitize(TARGET NAME): adds the sanitizer flags to TARGET when NAME is instrumented.
function(dkvins_sanitize target name)
  dkvins_sanitized(instrumented ${name})
  if(instrumented)
    target_compile_options(${target} PRIVATE ${DKVINS_SANITIZE_FLAGS})
  endif()
endfunction()

# dkvins_test(NAME SOURCES t.cpp DEPS dkvins_x ... [E2E_SOURCES e.cpp ...])
# A GoogleTest executable test_NAME; tests find ../shared through DKVINS_SOURCE_DIR.
# E2E_SOURCES: whole-pipeline runs on simulated or real sequences, built into test_NAME_e2e
# (ctest label e2e). Sanitizer builds leave them out: they exercise the same code as the unit
# tests, on 10-100x more data, and the Release suite runs them (scripts/test.sh release).
# In a sanitizer build only the tests of instrumented modules are built (NAME a module or, for
# the fault suite, "robustness": instrumented with "tests").
function(dkvins_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS;E2E_SOURCES" ${ARGN})
  set(scope ${name})
  if(NOT name IN_LIST DKVINS_MODULES)
    set(scope tests)
  endif()
  dkvins_sanitized(instrumented ${scope})
  if(DKVINS_SANITIZE AND NOT instrumented)
    message(STATUS "dkvins: sanitizer build: ${name} is not instrumented, its tests run in the Release suite only")
    return()
  endif()
  if(T_SOURCES)
    dkvins_gtest_executable(test_${name} unit "${T_SOURCES}" "${T_DEPS}")
  endif()
  if(T_E2E_SOURCES)
    if(DKVINS_SANITIZE)
      list(LENGTH T_E2E_SOURCES n)
      message(STATUS "dkvins: sanitizer build: the ${n} end-to-end test files of ${name} run in the Release suite only")
    else()
      dkvins_gtest_executable(test_${name}_e2e e2e "${T_E2E_SOURCES}" "${T_DEPS}")
    endif()
  endif()
endfunction()

function(dkvins_gtest_executable target label sources deps)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${deps} dkvins_test_support GTest::gtest GTest::gtest_main)
  target_compile_options(${target} PRIVATE ${DKVINS_WARNINGS})
  dkvins_sanitize(${target} tests)
  gtest_discover_tests(${target}
    DISCOVERY_TIMEOUT 120
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
    # One entry only: a ';' would split gtest_discover_tests' property list. The binary dir is
    # compiled into the test support library (DKVINS_DEFAULT_BINARY_DIR).
    PROPERTIES ENVIRONMENT "DKVINS_SOURCE_DIR=${PROJECT_SOURCE_DIR}" LABELS ${label})
endfunction()
