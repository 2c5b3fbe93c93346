# Every cmd_*.cpp adds one subcommand through CommandRegistrar.
file(GLOB DKVINS_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
list(APPEND DKVINS_COMMAND_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/run_common.cpp ${CMAKE_CURRENT_SOURCE_DIR}/run_info.cpp)
# Version and commit for `dkvins --version` and stats.json (the commit of the configure run).
execute_process(COMMAND git -C ${PROJECT_SOURCE_DIR} describe --always --dirty --abbrev=12
                OUTPUT_VARIABLE DKVINS_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT DKVINS_GIT_COMMIT)
  set(DKVINS_GIT_COMMIT "unknown")
endif()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/build_info.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.h @ONLY)
add_executable(dkvins main.cpp ${DKVINS_COMMAND_SOURCES})
target_include_directories(dkvins PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_options(dkvins PRIVATE ${DKVINS_WARNINGS})
dkvins_sanitize(dkvins apps)
# Link every module that exists; commands use what they need.
foreach(m IN LISTS DKVINS_MODULES)
  if(TARGET dkvins_${m})
    target_link_libraries(dkvins PRIVATE dkvins_${m})
  endif()
endforeach()
target_link_libraries(dkvins PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)
# The CLI sits at the top of the build tree: build/dkvins
set_target_properties(dkvins PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
