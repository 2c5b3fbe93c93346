add_library(dkvins_test_support STATIC test_paths.cpp bag_writer.cpp suite_scratch.cpp)
target_include_directories(dkvins_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(dkvins_test_support PUBLIC GTest::gtest)
target_compile_definitions(dkvins_test_support PRIVATE
  DKVINS_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DKVINS_DEFAULT_BINARY_DIR="${PROJECT_BINARY_DIR}")
