cmake_minimum_required(VERSION 3.25)
project(dkvins VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(DKVINS_WERROR "Treat warnings as errors" OFF)
option(DKVINS_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(DKVINS_BUILD_TESTS "Build the tests" ON)
option(DKVINS_BUILD_BENCH "Build the benchmarks" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d video calib3d)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# The browser viewer's HTTP server (src/viewer): Debian's libcpp-httplib-dev, a compiled library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)  # src/io/png_grey.cpp
# LibTorch (Debian libtorch-dev, CPU) runs the exported TorchScript models of the learned
# front-end, in the plugin libdkvins_torch.so (src/learned/CMakeLists.txt). OFF builds the
# classical system without it; the learned configs then stop with one line saying so (the test
# suite needs it: tests of the learned front-ends would fail).
option(DKVINS_WITH_TORCH "Build the LibTorch plugin of the learned front-ends" ON)
if(DKVINS_WITH_TORCH)
  find_package(Torch REQUIRED PATHS /usr/lib/x86_64-linux-gnu/cmake/Torch)
endif()
# LibTorch calls the BLAS symbols (sgemm_) of whichever library the dynamic linker searches
# first. Debian's Ceres links ATLAS's libf77blas.so.3 directly, so in our executables it came
# before the libblas.so.3 alternative (OpenBLAS, scripts/install_deps.sh) and LightGlue's
# attention ran on ATLAS, ~10x slower. Naming libblas.so.3 first on every link keeps it first.
set(DKVINS_BLAS_FIRST /usr/lib/x86_64-linux-gnu/libblas.so.3 CACHE FILEPATH
    "BLAS put first in the link order of every binary (empty: none)")
if(DKVINS_BLAS_FIRST AND EXISTS ${DKVINS_BLAS_FIRST})
  add_link_options("SHELL:-Wl,--push-state,--no-as-needed ${DKVINS_BLAS_FIRST} -Wl,--pop-state")
endif()

set(DKVINS_WARNINGS -Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(DKVINS_WERROR)
  list(APPEND DKVINS_WARNINGS -Werror)
endif()
# Sanitizer builds instrument the modules that handle memory by hand: parsers and binary formats,
# image buffers, the threaded pipeline, the server (DKVINS_SANITIZE_MODULES; "apps" is the CLI,
# "tests" the test support and the fault suite). The others -- Eigen/Ceres numerics and the
# LibTorch wrapper -- are compiled exactly as in Release, so ccache hands the sanitizer build the
# Release build's objects and whole runs (CLI and fault tests) run at Release speed; their unit
# tests run in the Release suite only (dkvins_test, cmake/DkvinsModule.cmake).
set(DKVINS_SANITIZE_MODULES "core;camera;io;sim;eval;frontend;loop;map;pipeline;viewer;apps;tests" CACHE STRING
    "Modules instrumented when DKVINS_SANITIZE is ON")
set(DKVINS_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -O2 -g)
if(DKVINS_SANITIZE)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/DkvinsModule.cmake)

# Modules, dependencies only downward (see ../shared/guide/ARCHITECTURE.md).
set(DKVINS_MODULES core camera imu io sim eval learned frontend backend filter loop map pipeline viewer)
foreach(m IN LISTS DKVINS_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${m}/CMakeLists.txt)
    add_subdirectory(src/${m})
  endif()
endforeach()

add_subdirectory(apps)

# `models` target: exports the learned models to TorchScript into ${CMAKE_BINARY_DIR}/models.
include(cmake/Models.cmake)

# `vocab_default` (in ALL): the default loop-closure vocabulary next to the dkvins executable.
include(cmake/DefaultVocabulary.cmake)

if(DKVINS_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
  include(cmake/DkvinsCliTest.cmake)
  add_subdirectory(tests/support)
  foreach(m IN LISTS DKVINS_MODULES ITEMS apps robustness models)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/${m}/CMakeLists.txt)
      add_subdirectory(tests/${m})
    endif()
  endforeach()
endif()

option(DKVINS_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
if(DKVINS_BUILD_FUZZERS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

if(DKVINS_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
