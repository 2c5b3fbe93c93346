# libFuzzer targets (clang only). scripts/fuzz.sh configures the build:
#   cmake -DDKVINS_BUILD_FUZZERS=ON -DCMAKE_CXX_COMPILER=clang++ \
#         -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link,address,undefined ...
# so every library is coverage-instrumented; each target links libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "fuzz/: libFuzzer needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()

# Was a real defect (core/config.cpp ReadNumberList assigned through a YAML::Node alias, so
# "T_BS: {rows: 4, data: x}" threw YAML::BadSubscript instead of ConfigError; repro in
# fuzz/regressions/sensor_yaml/, replayed by scripts/fuzz.sh), fixed: harnesses no longer tolerate YAML exceptions. ON only to triage.
option(DKVINS_FUZZ_TOLERATE_KNOWN "Harnesses tolerate YAML::Exception escapes (triage only)" OFF)

function(dkvins_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(fuzz_${name} ${F_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_files.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${name} PRIVATE ${F_DEPS})
  if(DKVINS_FUZZ_TOLERATE_KNOWN)
    target_compile_definitions(fuzz_${name} PRIVATE DKVINS_FUZZ_TOLERATE_KNOWN=1)
  endif()
endfunction()

# The config parser: only the option blocks are compiled in (not the whole estimator).
set(option_sources
  ${PROJECT_SOURCE_DIR}/src/pipeline/system_config.cpp
  ${PROJECT_SOURCE_DIR}/src/backend/estimator_options.cpp
  ${PROJECT_SOURCE_DIR}/src/filter/msckf_options.cpp
  ${PROJECT_SOURCE_DIR}/src/imu/preintegration_options.cpp
  ${PROJECT_SOURCE_DIR}/src/frontend/frontend_options.cpp
  ${PROJECT_SOURCE_DIR}/src/frontend/descriptor_options.cpp
  ${PROJECT_SOURCE_DIR}/src/frontend/learned_options.cpp
  ${PROJECT_SOURCE_DIR}/src/loop/loop_options.cpp
  ${PROJECT_SOURCE_DIR}/src/loop/keyframe_describer_options.cpp
  ${PROJECT_SOURCE_DIR}/src/map/live_map_options.cpp)
dkvins_fuzzer(system_config SOURCES fuzz_system_config.cpp ${option_sources} DEPS dkvins_core yaml-cpp fmt::fmt opencv_core)
dkvins_fuzzer(sensor_yaml SOURCES fuzz_sensor_yaml.cpp DEPS dkvins_io)
dkvins_fuzzer(euroc_csv SOURCES fuzz_euroc_csv.cpp DEPS dkvins_io)
dkvins_fuzzer(trajectory SOURCES fuzz_trajectory.cpp DEPS dkvins_io)
dkvins_fuzzer(feature_tracks SOURCES fuzz_feature_tracks.cpp DEPS dkvins_io)
dkvins_fuzzer(rosbag SOURCES fuzz_rosbag.cpp DEPS dkvins_io)
dkvins_fuzzer(cdr SOURCES fuzz_cdr.cpp DEPS dkvins_io)
dkvins_fuzzer(png SOURCES fuzz_png.cpp DEPS dkvins_io)
dkvins_fuzzer(uzhfpv SOURCES fuzz_uzhfpv.cpp DEPS dkvins_io)

# Vocabulary file loader (src/loop, merged from wip/vocab): only its own sources are compiled in.
if(EXISTS ${PROJECT_SOURCE_DIR}/src/loop/vocabulary_io.cpp)
  dkvins_fuzzer(vocabulary SOURCES fuzz_vocabulary.cpp
    ${PROJECT_SOURCE_DIR}/src/loop/vocabulary_io.cpp ${PROJECT_SOURCE_DIR}/src/loop/vocabulary.cpp
    ${PROJECT_SOURCE_DIR}/src/loop/binary_descriptor.cpp
    DEPS dkvins_core fmt::fmt Threads::Threads opencv_core)
  # Writes a small valid vocabulary as the seed (fuzz.sh runs it).
  add_executable(fuzz_vocabulary_seed vocabulary_seed.cpp
    ${PROJECT_SOURCE_DIR}/src/loop/vocabulary_io.cpp ${PROJECT_SOURCE_DIR}/src/loop/vocabulary.cpp
    ${PROJECT_SOURCE_DIR}/src/loop/binary_descriptor.cpp)
  target_include_directories(fuzz_vocabulary_seed PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(fuzz_vocabulary_seed PRIVATE dkvins_core fmt::fmt Threads::Threads opencv_core)
  target_link_options(fuzz_vocabulary_seed PRIVATE -fsanitize=address,undefined)
endif()

# Map file loader (`dkvins run --load-map`): only the file code and what it needs.
if(EXISTS ${PROJECT_SOURCE_DIR}/src/loop/map_io.cpp)
  set(map_sources ${PROJECT_SOURCE_DIR}/src/loop/map_io.cpp ${PROJECT_SOURCE_DIR}/src/loop/vocabulary_io.cpp
    ${PROJECT_SOURCE_DIR}/src/loop/vocabulary.cpp ${PROJECT_SOURCE_DIR}/src/loop/binary_descriptor.cpp)
  dkvins_fuzzer(map SOURCES fuzz_map.cpp ${map_sources} DEPS dkvins_core fmt::fmt Threads::Threads opencv_core Ceres::ceres)
  add_executable(fuzz_map_seed map_seed.cpp ${map_sources})
  target_include_directories(fuzz_map_seed PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(fuzz_map_seed PRIVATE dkvins_core fmt::fmt Threads::Threads opencv_core Ceres::ceres)
  target_link_options(fuzz_map_seed PRIVATE -fsanitize=address,undefined)
endif()
