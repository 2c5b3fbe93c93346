# Python tests of the model definitions and exporters (tools/models): each test_*.py here is one
# ctest. They need Debian's python3 with torch, onnx and numpy; not run under sanitizers (no C++).
if(DKVINS_SANITIZE)
  return()
endif()
set(DKVINS_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch, onnx and numpy (Debian packages)")
file(GLOB model_py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(t IN LISTS model_py_tests)
  get_filename_component(n ${t} NAME_WE)
  add_test(NAME py.${n} COMMAND ${DKVINS_PYTHON} -m unittest -v ${n} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  # A skipped case (shared data or built heads absent) marks the file's test as skipped in
  # ctest, not as passed: unittest exits 0 either way.
  set_tests_properties(py.${n} PROPERTIES LABELS python SKIP_REGULAR_EXPRESSION "OK \\(skipped=[0-9]+\\)"
    ENVIRONMENT "DKVINS_SOURCE_DIR=${PROJECT_SOURCE_DIR};DKVINS_BINARY_DIR=${PROJECT_BINARY_DIR};PYTHONPATH=${PROJECT_SOURCE_DIR}/tools/models")
endforeach()
