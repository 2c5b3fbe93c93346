add_library(dkvins_test_support STATIC test_paths.cpp bag_writer.cpp shared_product.cpp)
target_include_directories(dkvins_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(dkvins_test_support PUBLIC GTest::gtest)
dkvins_sanitize(dkvins_test_support tests)
target_compile_definitions(dkvins_test_support PRIVATE
  DKVINS_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DKVINS_DEFAULT_BINARY_DIR="${PROJECT_BINARY_DIR}")

# Rendered sequences shared by the processes of one test executable (rendered_sequence.h).
add_library(dkvins_test_products STATIC rendered_sequence.cpp)
target_link_libraries(dkvins_test_products PUBLIC dkvins_test_support dkvins_sim)
dkvins_sanitize(dkvins_test_products tests)
