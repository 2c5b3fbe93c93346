# Loop-closure tests. The default ORB vocabulary and the short simulated scene are built by the
# build (cmake/DefaultVocabulary.cmake, target vocab_default in ALL):
#   ${CMAKE_BINARY_DIR}/vocab/sim_scene      (dkvins sim, 3 s, also the "other scene" of the tests)
#   ${CMAKE_BINARY_DIR}/vocab/orb_default.bin (dkvins vocab build, k=10 L=4)
# The fixtures only make sure they exist (a build of some targets only may have skipped them).
add_test(NAME loop.fixture.sim_scene
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target vocab_default)
set_tests_properties(loop.fixture.sim_scene PROPERTIES FIXTURES_SETUP "loop_sim_scene;loop_vocab" TIMEOUT 300)
add_test(NAME loop.fixture.orb_default_vocabulary
  COMMAND ${CMAKE_COMMAND} -E md5sum ${DKVINS_VOCAB_DIR}/orb_default.bin)
set_tests_properties(loop.fixture.orb_default_vocabulary PROPERTIES
  FIXTURES_REQUIRED loop_sim_scene FIXTURES_SETUP loop_vocab TIMEOUT 60)

# `dkvins vocab build --config/--variant`: tiny builds (a few images, k=4 L=2) check that the
# config's front-end describes the images, that --frontend/--variant override it, and that bad
# input names the file / value. The ALIKED ones need the exported models (skipped otherwise;
# DKVINS_MODEL_DIR is honoured).
set(vocab_cli ${DKVINS_VOCAB_DIR}/cli)
set(vocab_tiny --dataset ${DKVINS_VOCAB_DIR}/sim_scene --max-images 1 --k 4 --levels 2 --seed 1)
file(WRITE ${vocab_cli}/bad_yaml.yaml "frontend: [tracker: aliked\n")
file(WRITE ${vocab_cli}/bad_key.yaml "frontend:\n  trackr: aliked\n")
set(dk $<TARGET_FILE:dkvins>)
set(no_model "model '[^']*' not found")
# Each checks the exit code and the output (dkvins_cli_test, cmake/DkvinsCliTest.cmake).
dkvins_cli_test(vocab_build_config_klt PREFIX loop.cli EXIT 0
  REGEX "frontend.tracker=klt \\(orb\\).*descriptor=orb from 1 images"
  COMMAND ${dk} vocab build --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml ${vocab_tiny}
          --out ${vocab_cli}/klt.bin)
dkvins_cli_test(vocab_build_config_aliked_t16 PREFIX loop.cli EXIT 0 TIMEOUT 300 SKIP_REGEX "${no_model}"
  REGEX "frontend.tracker=aliked learned.variant=t16.*from 1 images"
  COMMAND ${dk} vocab build --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu_aliked_t16.yaml ${vocab_tiny}
          --features 200 --out ${vocab_cli}/aliked_t16.bin)
dkvins_cli_test(vocab_build_variant_overrides_config PREFIX loop.cli EXIT 0 TIMEOUT 300 SKIP_REGEX "${no_model}"
  REGEX "frontend.tracker=aliked learned.variant=t16.*from 1 images"
  COMMAND ${dk} vocab build --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu_aliked.yaml --variant t16
          ${vocab_tiny} --features 200 --out ${vocab_cli}/aliked_t16_variant.bin)
dkvins_cli_test(vocab_build_frontend_overrides_config PREFIX loop.cli EXIT 0
  REGEX "frontend.tracker=klt .*descriptor=orb from 1 images"
  COMMAND ${dk} vocab build --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu_aliked.yaml --frontend klt
          ${vocab_tiny} --out ${vocab_cli}/klt_override.bin)
dkvins_cli_test(vocab_build_missing_config PREFIX loop.cli EXIT 2 SHORT_ERROR NO_FIXTURE
  REGEX "error: .*cli/no_such.yaml: cannot open file"
  COMMAND ${dk} vocab build --config ${vocab_cli}/no_such.yaml ${vocab_tiny} --out ${vocab_cli}/x.bin)
dkvins_cli_test(vocab_build_bad_yaml PREFIX loop.cli EXIT 2 SHORT_ERROR NO_FIXTURE REGEX "error: .*bad_yaml.yaml"
  COMMAND ${dk} vocab build --config ${vocab_cli}/bad_yaml.yaml ${vocab_tiny} --out ${vocab_cli}/x.bin)
dkvins_cli_test(vocab_build_unknown_key PREFIX loop.cli EXIT 2 SHORT_ERROR NO_FIXTURE REGEX "error: .*bad_key.yaml.*trackr"
  COMMAND ${dk} vocab build --config ${vocab_cli}/bad_key.yaml ${vocab_tiny} --out ${vocab_cli}/x.bin)
dkvins_cli_test(vocab_build_bad_variant PREFIX loop.cli EXIT 2 SHORT_ERROR NO_FIXTURE
  REGEX "error: frontend.learned.variant: ALIKED has t16, n16, n32, got 'x9'"
  COMMAND ${dk} vocab build --frontend aliked --variant x9 ${vocab_tiny} --out ${vocab_cli}/x.bin)
dkvins_cli_test(vocab_build_variant_needs_learned_frontend PREFIX loop.cli EXIT 2 SHORT_ERROR NO_FIXTURE
  REGEX "error: frontend.tracker 'klt' is not a learned tracker"
  COMMAND ${dk} vocab build --variant t16 ${vocab_tiny} --out ${vocab_cli}/x.bin)

if(NOT DKVINS_SANITIZE)
  # Loop closure with a learned front-end, end to end: an XFeat vocabulary built from the
  # front-end's own extraction (loop.reuse_frontend_features), then a run whose keyframes are
  # described with the tracker's features instead of a second network run (all of them: the
  # images of the window's keyframes are kept through a static start). LibTorch inference of a
  # whole run: Release suite only (label e2e), like the e2e gtest executables.
  file(READ ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu_xfeat.yaml xfeat_config)
  # The shipped config's own loop: block (ORB keyframe descriptors) is replaced by one on XFeat's.
  string(FIND "${xfeat_config}" "\nloop:" loop_at)
  if(loop_at GREATER -1)
    string(SUBSTRING "${xfeat_config}" 0 ${loop_at} xfeat_config)
  endif()
  # Every frame a descriptor frame, so that every keyframe has the front-end's features to reuse
  # (with the shipped describe_interval only the keyframes on descriptor frames have them, the
  # others are described by the loop closer's own extraction).
  string(REPLACE "describe_interval: 8" "describe_interval: 1" xfeat_config "${xfeat_config}")
  string(FIND "${xfeat_config}" "describe_interval: 1" every_frame_at)
  if(every_frame_at EQUAL -1)
    message(FATAL_ERROR "tests/loop: configs/euroc/stereo_imu_xfeat.yaml no longer says 'describe_interval: 8'")
  endif()
  file(WRITE ${vocab_cli}/xfeat_loop.yaml "${xfeat_config}\nloop:\n  enabled: true\n  descriptor: frontend\n  vocabulary: ${vocab_cli}/xfeat.bin\n")
  dkvins_cli_test(vocab_build_xfeat_frontend_features PREFIX loop.cli EXIT 0 E2E TIMEOUT 300 SKIP_REGEX "${no_model}"
    FIXTURES_SETUP loop_xfeat_vocab
    REGEX "keypoints: the front-end's extraction.*descriptor=xfeat from [0-9]+ images"
    COMMAND ${dk} vocab build --config ${vocab_cli}/xfeat_loop.yaml --dataset ${DKVINS_VOCAB_DIR}/sim_scene --every 3
            --k 4 --levels 2 --seed 1 --out ${vocab_cli}/xfeat.bin)
  dkvins_cli_test(run_xfeat_describes_with_frontend_features PREFIX loop.cli EXIT 0 E2E SKIP_REGEX "${no_model}"
    FIXTURES_REQUIRED loop_xfeat_vocab TIMEOUT 600
    REGEX "loop closure: all [1-9][0-9]* described keyframes used the front-end's features"
    COMMAND ${dk} run --dataset ${DKVINS_VOCAB_DIR}/sim_scene --config ${vocab_cli}/xfeat_loop.yaml
            --out ${vocab_cli}/xfeat_run --deterministic --no-progress --overwrite)
endif()

file(GLOB loop_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(loop_tests AND TARGET dkvins_loop)
  add_executable(test_loop ${loop_tests})
  target_link_libraries(test_loop PRIVATE dkvins_loop dkvins_io dkvins_test_support opencv_imgcodecs
                        GTest::gtest GTest::gtest_main)
  target_compile_options(test_loop PRIVATE ${DKVINS_WARNINGS})
  dkvins_sanitize(test_loop tests)
  gtest_discover_tests(test_loop
    DISCOVERY_TIMEOUT 120
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
    # One ENVIRONMENT entry only: a ';' here would split the property list (the binary dir is
    # compiled into the test support library as the default).
    PROPERTIES FIXTURES_REQUIRED loop_vocab ENVIRONMENT "DKVINS_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
