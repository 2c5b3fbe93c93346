# Benchmarks: dkvins_bench_vio (end-to-end VIO accuracy / speed / memory against the targets of
# the VIO issue), dkvins_bench_preintegration and dkvins_bench_image_decode (Google Benchmark
# micro-benchmarks of hot paths).
# Both sit at the top of the build tree, next to the dkvins CLI.

add_executable(dkvins_bench_vio vio_bench.cpp)
target_link_libraries(dkvins_bench_vio PRIVATE dkvins_pipeline dkvins_sim dkvins_eval CLI11::CLI11
                      nlohmann_json::nlohmann_json fmt::fmt)
target_compile_options(dkvins_bench_vio PRIVATE ${DKVINS_WARNINGS})
target_compile_definitions(dkvins_bench_vio PRIVATE DKVINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(dkvins_bench_vio PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The MSCKF's SLAM features (msckf.max_slam_features) against the sliding window (issue 20).
add_executable(dkvins_bench_msckf_slam msckf_slam_bench.cpp)
target_link_libraries(dkvins_bench_msckf_slam PRIVATE dkvins_pipeline dkvins_sim dkvins_eval CLI11::CLI11 fmt::fmt)
target_compile_options(dkvins_bench_msckf_slam PRIVATE ${DKVINS_WARNINGS})
target_compile_definitions(dkvins_bench_msckf_slam PRIVATE DKVINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(dkvins_bench_msckf_slam PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(dkvins_bench_preintegration preintegration_bench.cpp)
  target_link_libraries(dkvins_bench_preintegration PRIVATE dkvins_imu dkvins_backend benchmark::benchmark)
  target_compile_options(dkvins_bench_preintegration PRIVATE ${DKVINS_WARNINGS})
  set_target_properties(dkvins_bench_preintegration PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  add_executable(dkvins_bench_image_decode image_decode_bench.cpp)
  target_link_libraries(dkvins_bench_image_decode PRIVATE dkvins_io benchmark::benchmark opencv_imgcodecs)
  target_compile_options(dkvins_bench_image_decode PRIVATE ${DKVINS_WARNINGS})
  target_compile_definitions(dkvins_bench_image_decode PRIVATE DKVINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(dkvins_bench_image_decode PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
else()
  message(STATUS "dkvins: Google Benchmark not found, dkvins_bench_preintegration and dkvins_bench_image_decode skipped")
endif()

# Smoke tests of the benchmark's plumbing (argument errors, one short real-data case end to end).
# They check that it runs and evaluates, never its timings.
if(DKVINS_BUILD_TESTS)
  add_test(NAME bench_vio_unknown_case COMMAND dkvins_bench_vio --cases no_such_case)
  set_tests_properties(bench_vio_unknown_case PROPERTIES WILL_FAIL TRUE LABELS bench)
  add_test(NAME bench_vio_eqvio_smoke
           COMMAND dkvins_bench_vio --cases eqvio_mono_imu --repeat 1 --deterministic
                   --json ${PROJECT_BINARY_DIR}/bench_vio_smoke.json)
  set_tests_properties(bench_vio_eqvio_smoke PROPERTIES
                       PASS_REGULAR_EXPRESSION "eqvio_mono_imu +ASL original[^\n]+\n[^\n]*vicon2gt[^\n]*\n(.|\n)* 0 case error"
                       FAIL_REGULAR_EXPRESSION "n/a|ERROR"
                       SKIP_REGULAR_EXPRESSION "SKIPPED: absent"
                       LABELS bench TIMEOUT 300)
  # Real-time playback at the real slice's clock: the latency and dropped-frame columns are filled
  # (at 4x it failed once at load 10, an n/a in its table; at 1x the slice still plays in 5 s).
  add_test(NAME bench_vio_realtime_smoke
           COMMAND dkvins_bench_vio --cases micro_stereo_imu --repeat 1 --realtime 1)
  set_tests_properties(bench_vio_realtime_smoke PROPERTIES
                       PASS_REGULAR_EXPRESSION "micro_stereo_imu [^\n]* [0-9]+\\.[0-9]+ / [0-9]+\\.[0-9]+ +[0-9]+ *\n(.|\n)*real-time playback at 1x(.|\n)* 0 case error"
                       FAIL_REGULAR_EXPRESSION "n/a|ERROR"
                       SKIP_REGULAR_EXPRESSION "SKIPPED: absent"
                       LABELS bench TIMEOUT 300)
  add_test(NAME bench_vio_realtime_excludes_deterministic
           COMMAND dkvins_bench_vio --cases micro_stereo_imu --realtime 1 --deterministic)
  set_tests_properties(bench_vio_realtime_excludes_deterministic PROPERTIES WILL_FAIL TRUE LABELS bench)
endif()

# dkvins_bench_learned: speed and memory of the learned extractors and matchers (issues 4, 5).
add_executable(dkvins_bench_learned learned_bench.cpp)
target_link_libraries(dkvins_bench_learned PRIVATE dkvins_frontend dkvins_learned CLI11::CLI11 fmt::fmt
                      opencv_imgcodecs)
target_compile_options(dkvins_bench_learned PRIVATE ${DKVINS_WARNINGS})
target_compile_definitions(dkvins_bench_learned PRIVATE DKVINS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           DKVINS_BINARY_DIR="${PROJECT_BINARY_DIR}")
set_target_properties(dkvins_bench_learned PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# dkvins_bench_map: rasterizer forward/backward and photometric loss timings (issue 21).
add_executable(dkvins_bench_map map_bench.cpp)
target_link_libraries(dkvins_bench_map PRIVATE dkvins_map CLI11::CLI11 fmt::fmt)
target_compile_options(dkvins_bench_map PRIVATE ${DKVINS_WARNINGS})
set_target_properties(dkvins_bench_map PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# dkvins_map_diagnose: what limits the splat map's PSNR on a simulated sequence (issue 21, docs/map.md).
add_executable(dkvins_map_diagnose map_diagnose.cpp)
target_link_libraries(dkvins_map_diagnose PRIVATE dkvins_map dkvins_sim dkvins_io CLI11::CLI11 fmt::fmt)
target_compile_options(dkvins_map_diagnose PRIVATE ${DKVINS_WARNINGS})
set_target_properties(dkvins_map_diagnose PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# dkvins_bench_frontend: front-ends (trackers) clean and under image degradations: matches,
# inliers, track lengths, repeatability, time, optionally VIO ATE (docs/bench_frontend.md).
add_library(dkvins_frontend_bench STATIC frontend_bench.cpp)
target_include_directories(dkvins_frontend_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dkvins_frontend_bench PUBLIC dkvins_pipeline dkvins_sim dkvins_eval nlohmann_json::nlohmann_json)
target_compile_options(dkvins_frontend_bench PRIVATE ${DKVINS_WARNINGS})
add_executable(dkvins_bench_frontend frontend_bench_main.cpp)
target_link_libraries(dkvins_bench_frontend PRIVATE dkvins_frontend_bench CLI11::CLI11 fmt::fmt)
target_compile_options(dkvins_bench_frontend PRIVATE ${DKVINS_WARNINGS})
set_target_properties(dkvins_bench_frontend PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
if(DKVINS_BUILD_TESTS)
  # Whole-pipeline runs of the benchmark (the real slice, a rendered sequence): Release suite only.
  dkvins_test(bench E2E_SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/frontend_bench_test.cpp
              DEPS dkvins_frontend_bench dkvins_io)
endif()
