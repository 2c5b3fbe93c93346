# CLI tests of `dkvins`: each checks the exit code AND the output (cli_check.cmake).
set(cli_dir ${PROJECT_BINARY_DIR}/tests/apps/work)
file(MAKE_DIRECTORY ${cli_dir})
set(dk $<TARGET_FILE:dkvins>)
set(micro ${PROJECT_SOURCE_DIR}/../shared/data/euroc_v101_micro)
set(scene ${PROJECT_BINARY_DIR}/vocab/sim_scene)   # 3 s simulated, built with the default vocabulary

# dkvins_cli_test: cmake/DkvinsCliTest.cmake.

# The 3 s scene and the default vocabulary come from the build (vocab_default, in ALL); the
# loop_sim_scene fixture of tests/loop only makes sure a partial build made them. The demo and
# loop-run tests below use no fixture: they check what the build alone leaves behind.

# --- version, help, usage errors (exit 2, one `dkvins: error:` line)
dkvins_cli_test(version EXIT 0 REGEX "^dkvins [0-9]+\\.[0-9]+\\.[0-9]+ \\(commit [0-9a-z-]+, " COMMAND ${dk} --version)
dkvins_cli_test(version_subcommand EXIT 0 REGEX "^dkvins [0-9]+\\.[0-9]+\\.[0-9]+ \\(commit " COMMAND ${dk} version)
dkvins_cli_test(help EXIT 0 REGEX "Subcommands:.*run.*eval" COMMAND ${dk} --help)
dkvins_cli_test(help_subcommand EXIT 0 REGEX "Usage: .*run.*--dataset.*--overwrite" COMMAND ${dk} help run)
dkvins_cli_test(help_sub_subcommand EXIT 0 REGEX "Train a vocabulary.*Usage: build .*--k" COMMAND ${dk} help vocab build)
dkvins_cli_test(help_unknown EXIT 2 SHORT_ERROR REGEX "dkvins: error: help: no subcommand 'nosuch'" COMMAND ${dk} help nosuch)
dkvins_cli_test(no_subcommand EXIT 2 SHORT_ERROR REGEX "dkvins: error: A subcommand is required" COMMAND ${dk})
dkvins_cli_test(missing_option EXIT 2 SHORT_ERROR REGEX "dkvins: error: --config is required \\(see `dkvins help run`\\)"
                COMMAND ${dk} run --dataset x --out y)
dkvins_cli_test(unknown_option EXIT 2 SHORT_ERROR REGEX "dkvins: error: unknown argument\\(s\\): --bogus \\(see `dkvins help run`\\)"
                COMMAND ${dk} run --bogus)
dkvins_cli_test(unknown_option_nested EXIT 2 SHORT_ERROR REGEX "dkvins: error: unknown argument\\(s\\): --bogus \\(see `dkvins help vocab info`\\)"
                COMMAND ${dk} vocab info --bogus)
dkvins_cli_test(bad_log_level EXIT 2 SHORT_ERROR REGEX "dkvins: error: --log-level: " COMMAND ${dk} version --log-level loud)
dkvins_cli_test(missing_dataset EXIT 2 SHORT_ERROR REGEX "dkvins: error: .*nowhere.*not found"
                COMMAND ${dk} run --dataset ${cli_dir}/nowhere --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml
                        --out ${cli_dir}/nowhere_out)
# ROS bags (bags themselves are made by python3-rosbag in tests/io, tests/pipeline, tests/robustness)
dkvins_cli_test(bag_missing EXIT 2 SHORT_ERROR NO_FIXTURE REGEX "dkvins: error: .*nowhere.bag: bag file not found"
                COMMAND ${dk} run --dataset ${cli_dir}/nowhere.bag --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml
                        --out ${cli_dir}/nowhere_bag_out)
dkvins_cli_test(bag_info_missing EXIT 2 SHORT_ERROR NO_FIXTURE REGEX "dkvins: error: .*nowhere.bag: bag file not found"
                COMMAND ${dk} bag info ${cli_dir}/nowhere.bag)
dkvins_cli_test(topics_need_a_bag EXIT 2 SHORT_ERROR NO_FIXTURE REGEX "dkvins: error: --topics: only for a ROS bag dataset"
                COMMAND ${dk} run --dataset ${cli_dir}/some_folder --topics /a,/b --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml
                        --out ${cli_dir}/topics_out)
# rosbag2 (sqlite3 + CDR, written by tools/euroc_to_rosbag2.py with Python's sqlite3): bag info, and run
dkvins_cli_test(bag2_info_lists_topics EXIT 0
                REGEX "format: +rosbag2 \\(sqlite3: .*/cam0/image_raw +61 msgs +20.00 Hz +sensor_msgs/msg/CompressedImage.*/imu0 +601 msgs +200.00 Hz +sensor_msgs/msg/Imu"
                COMMAND sh -c "rm -rf ${cli_dir}/scene_rosbag2 && /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/euroc_to_rosbag2.py ${scene} ${cli_dir}/scene_rosbag2 --encoding png && ${dk} bag info ${cli_dir}/scene_rosbag2 && ${dk} run --dataset ${cli_dir}/scene_rosbag2 --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml --out ${cli_dir}/scene_rosbag2_run --overwrite --quiet")
dkvins_cli_test(bag2_damaged_is_refused EXIT 2 SHORT_ERROR NO_FIXTURE REGEX "dkvins: error: .*bad.db3: cannot open the sqlite3 database|dkvins: error: .*bad.db3: not a rosbag2 database"
                COMMAND sh -c "echo nonsense > ${cli_dir}/bad.db3 && ${dk} bag info ${cli_dir}/bad.db3")
# vocab info and vocab bench take the file the same way (--vocab FILE; FILE also works)
dkvins_cli_test(vocab_info_flag EXIT 0 REGEX "descriptor" COMMAND ${dk} vocab info --vocab ${PROJECT_BINARY_DIR}/vocab/orb_default.bin)
dkvins_cli_test(vocab_info_positional EXIT 0 REGEX "descriptor" COMMAND ${dk} vocab info ${PROJECT_BINARY_DIR}/vocab/orb_default.bin)

# --- run: global options after the subcommand, --quiet, plain progress lines, stats.json
set(run_scene ${dk} run --dataset ${scene} --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml)
dkvins_cli_test(run_quiet_after_subcommand EXIT 0 REGEX "dkvins run: 61 frames" FORBID "progress:|\\[info\\]"
                COMMAND ${run_scene} --out ${cli_dir}/quiet --overwrite --quiet --log-level warn)
dkvins_cli_test(run_progress_plain_lines EXIT 0 REGEX "progress: 61/61 frames, [0-9.]+ fps in [0-9]+s" FORBID "\r"
                COMMAND ${run_scene} --out ${cli_dir}/progress --overwrite)
dkvins_cli_test(run_stats_records_the_run EXIT 0
                REGEX "\"run\": {.*\"build_type\".*\"command_line\": .*\"--overwrite\".*\"config\": {.*\"loop\": {.*\"config_file\": \"[^\"]*stereo_imu.yaml\".*\"cpu_cores\": [1-9].*\"dataset\": \"[^\"]*sim_scene\".*\"dataset_layout\": \"euroc_asl\".*\"frontend\": \"klt\".*\"git_commit\": \"[0-9a-z-]+\".*\"version\": \"[0-9.]+\""
                COMMAND sh -c "${dk} run --dataset ${scene} --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml --out ${cli_dir}/stats --overwrite --quiet && cat ${cli_dir}/stats/stats.json")

# --- optional outputs: state.csv (read by eval as a trajectory) and landmarks.ply (grey images: r = g = b)
dkvins_cli_test(run_writes_state_csv_and_landmarks_ply EXIT 0
                REGEX "wrote [^\n]*state.csv,landmarks.ply \\([1-9][0-9]* points\\).*ATE +0\\.00[0-9]+ .*state.csv.*element vertex [1-9][0-9]*"
                COMMAND sh -c "${dk} run --dataset ${scene} --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml --out ${cli_dir}/outputs --overwrite --quiet --state-csv --landmarks-ply && ${dk} eval --est ${cli_dir}/outputs/state.csv --gt ${scene}/mav0/state_groundtruth_estimate0/data.csv && head -c 120 ${cli_dir}/outputs/landmarks.ply")

# --- --out refuses an earlier run; --overwrite replaces it and removes its stale files
dkvins_cli_test(out_refuses_earlier_run EXIT 2 SHORT_ERROR
                REGEX "dkvins: error: --out [^ ]*/earlier holds an earlier run \\(trajectory.tum, keyframes.tum, .*stats.json\\): pass --overwrite"
                FORBID "dkvins run:"
                COMMAND sh -c "${dk} run --dataset ${scene} --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo.yaml --out ${cli_dir}/earlier --overwrite --quiet --max-frames 20 >/dev/null && ${dk} run --dataset ${scene} --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo.yaml --out ${cli_dir}/earlier --max-frames 20")
file(WRITE ${cli_dir}/loop_off.yaml "estimator:\n  mode: stereo\nloop:\n  enabled: false\n")
dkvins_cli_test(overwrite_removes_stale_outputs EXIT 0
                REGEX "removed [^ ]*/stale/trajectory_loop.tum of the earlier run.*loop closure: off.*stale: trajectory.tum stats.json keyframes.tum calibration.yaml end"
                COMMAND sh -c "mkdir -p ${cli_dir}/stale && echo '1 0 0 0 0 0 0 1' > ${cli_dir}/stale/trajectory_loop.tum && echo old > ${cli_dir}/stale/stats.json && ${dk} run --dataset ${scene} --config ${cli_dir}/loop_off.yaml --out ${cli_dir}/stale --overwrite --quiet --max-frames 20 && printf 'stale: ' && ls ${cli_dir}/stale | grep -v tmp | sort -r | tr '\\n' ' ' && echo end")

# --- --gt is read and checked before the first frame
file(WRITE ${cli_dir}/far_gt.tum "1000000.0 0 0 0 0 0 0 1\n1000001.0 0 0 0 0 0 0 1\n")
dkvins_cli_test(gt_no_overlap_before_the_run EXIT 2 SHORT_ERROR
                REGEX "dkvins: error: --gt [^ ]*far_gt.tum: its poses \\(1000000.000 .. 1000001.000 s\\) do not overlap the dataset's frames"
                FORBID "progress:|dkvins run:|vocabulary"
                COMMAND ${run_scene} --out ${cli_dir}/gt_far --overwrite --gt ${cli_dir}/far_gt.tum)
dkvins_cli_test(gt_folder EXIT 2 SHORT_ERROR REGEX "dkvins: error: --gt [^ ]*sim_scene: is a folder, expected a trajectory file .*, e\\.g\\. [^ ]*state_groundtruth_estimate0/data.csv"
                FORBID "progress:|dkvins run:"
                COMMAND ${run_scene} --out ${cli_dir}/gt_folder --overwrite --gt ${scene})
dkvins_cli_test(gt_missing EXIT 2 SHORT_ERROR REGEX "dkvins: error: --gt [^ ]*no_such.tum: not found"
                COMMAND ${run_scene} --out ${cli_dir}/gt_missing --overwrite --gt ${cli_dir}/no_such.tum)

# --- TUM-VI / UZH-FPV layouts (issue 19): recognized from the folder's contents, their own
# calibration used, their ground truth read by run --gt and eval; a UZH-FPV folder without a
# calibration says what to pass. 3 s at 10 Hz (31 frames) with the shipped configs/tumvi and
# configs/uzhfpv; the runs are E2E (Release suite).
set(layout_sim "${dk} sim --duration 3 --camera-rate 10 --camera kb4 --quiet")  # one string: it goes into sh -c
dkvins_cli_test(tumvi_layout_runs EXIT 0 NO_FIXTURE E2E TIMEOUT 300 REGEX "\"dataset_layout\": \"tumvi\".*ATE .*[0-9]"
                COMMAND sh -c "${layout_sim} --layout tumvi --out ${cli_dir}/tumvi >/dev/null && ${dk} run --dataset ${cli_dir}/tumvi --config ${PROJECT_SOURCE_DIR}/configs/tumvi/stereo_imu.yaml --out ${cli_dir}/tumvi_run --overwrite --quiet --deterministic --gt ${cli_dir}/tumvi/mav0/mocap0/data.csv >/dev/null && grep dataset_layout ${cli_dir}/tumvi_run/stats.json && ${dk} eval --est ${cli_dir}/tumvi_run/trajectory.tum --gt ${cli_dir}/tumvi/mav0/mocap0/data.csv")
dkvins_cli_test(uzhfpv_layout_runs EXIT 0 NO_FIXTURE E2E TIMEOUT 300 REGEX "\"dataset_layout\": \"uzhfpv\".*ATE .*[0-9]"
                COMMAND sh -c "${layout_sim} --layout uzhfpv --out ${cli_dir}/uzhfpv >/dev/null && ${dk} run --dataset ${cli_dir}/uzhfpv --config ${PROJECT_SOURCE_DIR}/configs/uzhfpv/stereo_imu.yaml --out ${cli_dir}/uzhfpv_run --overwrite --quiet --deterministic --gt ${cli_dir}/uzhfpv/groundtruth.txt >/dev/null && grep dataset_layout ${cli_dir}/uzhfpv_run/stats.json && ${dk} eval --est ${cli_dir}/uzhfpv_run/trajectory.tum --gt ${cli_dir}/uzhfpv/groundtruth.txt")
file(WRITE ${cli_dir}/uzh_nocalib/left_images.txt "# id timestamp image_name\n")
file(WRITE ${cli_dir}/uzh_nocalib/imu.txt "# id timestamp ang_vel_x ang_vel_y ang_vel_z lin_acc_x lin_acc_y lin_acc_z\n")
dkvins_cli_test(uzhfpv_without_calibration EXIT 2 SHORT_ERROR NO_FIXTURE
                REGEX "dkvins: error: [^ ]*uzh_nocalib: a UZH-FPV sequence carries no calibration: pass --calib camchain.yaml --imu imu.yaml"
                COMMAND ${dk} run --dataset ${cli_dir}/uzh_nocalib --config ${PROJECT_SOURCE_DIR}/configs/uzhfpv/stereo_imu.yaml
                        --out ${cli_dir}/uzh_nocalib_out)
dkvins_cli_test(sim_unknown_layout EXIT 2 SHORT_ERROR NO_FIXTURE REGEX "dkvins: error: --layout 'kitti': expected euroc, tumvi, uzhfpv or rosbag"
                COMMAND ${dk} sim --out ${cli_dir}/kitti --layout kitti --duration 3 --quiet)
# Rolling shutter: the line delay goes into the sensor.yaml; layouts without one and readouts longer
# than a frame are refused.
dkvins_cli_test(sim_line_delay_in_sensor_yaml EXIT 0 NO_FIXTURE REGEX "line_delay_s: 3e-05"
                COMMAND sh -c "${dk} sim --out ${cli_dir}/rolling --features-only --duration 3 --line-delay-us 30 --quiet >/dev/null && grep line_delay_s ${cli_dir}/rolling/mav0/cam1/sensor.yaml")
dkvins_cli_test(sim_line_delay_needs_euroc_layout EXIT 2 SHORT_ERROR NO_FIXTURE
                REGEX "dkvins: error: dkvins sim: --line-delay-us needs --layout euroc"
                COMMAND ${dk} sim --out ${cli_dir}/rolling_tumvi --layout tumvi --line-delay-us 30 --duration 3 --quiet)
dkvins_cli_test(sim_line_delay_readout_longer_than_a_frame EXIT 2 SHORT_ERROR NO_FIXTURE
                REGEX "dkvins: error: simulator options: line delay 200 us reads 480 rows out in 96 ms, longer than a frame at 20 Hz"
                COMMAND ${dk} sim --out ${cli_dir}/rolling_slow --features-only --line-delay-us 200 --duration 3 --quiet)

# --- loop closure: feature-track input says once that it is off and why
dkvins_cli_test(feature_tracks_loop_off EXIT 0 REGEX "loop closure: off.*loop closure off: the input is feature tracks, it has no images"
                COMMAND sh -c "${dk} sim --out ${cli_dir}/features --features-only --duration 3 --quiet >/dev/null && ${dk} run --dataset ${cli_dir}/features --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml --out ${cli_dir}/features_run --overwrite --quiet")
# A relative loop.vocabulary is looked up next to the config and the executable, never in the
# working directory: run from a folder holding vocab/not_built.bin and still fall back (one warning).
file(WRITE ${cli_dir}/cfg/not_built_vocab.yaml "estimator:\n  mode: stereo_imu\nloop:\n  enabled: true\n  vocabulary: vocab/not_built.bin\n")
dkvins_cli_test(missing_vocabulary_falls_back EXIT 0
                REGEX "vocabulary 'vocab/not_built.bin' not found \\([^)]*/cfg/vocab/not_built.bin, [^)]*/vocab/not_built.bin\\); using the default ORB vocabulary with ORB keyframe descriptors.*loop closure: [0-9]+ keyframes"
                COMMAND sh -c "mkdir -p ${cli_dir}/cwd/vocab && cp ${PROJECT_BINARY_DIR}/vocab/orb_default.bin ${cli_dir}/cwd/vocab/not_built.bin && cd ${cli_dir}/cwd && ${dk} run --dataset ${scene} --config ${cli_dir}/cfg/not_built_vocab.yaml --out ${cli_dir}/not_built --overwrite --no-progress")

# --- the README's first command's flow: the demo, then a loop run that finds loops with only the
# vocabulary the build made (no test fixture before it; run from another working directory)
dkvins_cli_test(demo_has_loop_closure EXIT 0 TIMEOUT 300 NO_FIXTURE E2E
                REGEX "loop closure: [0-9]+ keyframes, .*ATE \\(SE3-aligned"
                FORBID "loop closure: off|no vocabulary"
                COMMAND sh -c "cd ${cli_dir} && ${dk} demo --out ${cli_dir}/demo --duration 8 --quiet")
dkvins_cli_test(loop_run_with_build_vocabulary_finds_loops EXIT 0 TIMEOUT 600 NO_FIXTURE E2E
                REGEX "loop closure: [0-9]+ keyframes, [0-9]+ candidates, [1-9][0-9]* verified"
                COMMAND sh -c "test -f ${cli_dir}/loop16/mav0/cam0/data.csv || ${dk} sim --out ${cli_dir}/loop16 --trajectory loop --duration 16 --seed 3 --quiet && cd / && ${dk} run --dataset ${cli_dir}/loop16 --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml --out ${cli_dir}/loop16_run --overwrite --quiet")

# --- every shipped config runs on the real micro slice (a few frames), or fails at once with one
# short line naming what is missing (learned models not exported, DISK weights not downloaded)
file(GLOB shipped_configs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/euroc/*.yaml)
foreach(cfg IN LISTS shipped_configs)
  get_filename_component(n ${cfg} NAME_WE)
  set(code 0)
  set(kind)
  if(n MATCHES "aliked|xfeat|disk")
    set(code "0|2")   # 2 only with the one-line "model ... not found" / fetch_models.sh message
    set(kind E2E)     # LibTorch inference: Release suite only
  endif()
  dkvins_cli_test(config_runs_on_micro.${n} EXIT "${code}" SHORT_ERROR REQUIRE ${micro}/mav0/cam0/data.csv TIMEOUT 300 ${kind}
                  REGEX "dkvins run: 2 frames|dkvins: error: [^\n]*(model|weights|fetch_models)"
                  COMMAND ${dk} run --dataset ${micro} --config ${cfg} --out ${cli_dir}/micro_${n} --overwrite --quiet
                          --max-frames 2)
endforeach()

# --- LibTorch is a plugin loaded on first use: a learned config without it stops with one line
# naming the place searched ($DKVINS_TORCH_PLUGIN, when set, is the only one), a file that is not a
# shared library with dlopen's reason; the KLT config never loads it.
file(WRITE ${cli_dir}/not_a_plugin.so "not a shared library\n")
set(needs_xfeat "(test -f ${PROJECT_BINARY_DIR}/models/xfeat.pt || (echo 'SKIPPED: xfeat.pt not exported' && false))")
dkvins_cli_test(learned_config_without_torch_plugin_says_so EXIT 2 SHORT_ERROR REQUIRE ${micro}/mav0/cam0/data.csv
                REGEX "dkvins: error: [^\n]*the learned front-ends need LibTorch, loaded at run time from libdkvins_torch.so: not found \\(searched ${cli_dir}/no_such_dir/libdkvins_torch.so\\)"
                COMMAND sh -c "${needs_xfeat} && DKVINS_TORCH_PLUGIN=${cli_dir}/no_such_dir/libdkvins_torch.so ${dk} run --dataset ${micro} --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu_xfeat.yaml --out ${cli_dir}/no_plugin --overwrite --quiet --max-frames 2"
                SKIP_REGEX "SKIPPED: xfeat.pt not exported")
dkvins_cli_test(learned_config_with_a_broken_plugin_names_it EXIT 2 SHORT_ERROR REQUIRE ${micro}/mav0/cam0/data.csv
                REGEX "dkvins: error: [^\n]*the LibTorch plugin '${cli_dir}/not_a_plugin.so' could not be loaded: "
                COMMAND sh -c "${needs_xfeat} && DKVINS_TORCH_PLUGIN=${cli_dir}/not_a_plugin.so ${dk} run --dataset ${micro} --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu_xfeat.yaml --out ${cli_dir}/broken_plugin --overwrite --quiet --max-frames 2"
                SKIP_REGEX "SKIPPED: xfeat.pt not exported")
dkvins_cli_test(klt_config_runs_without_torch_plugin EXIT 0 REQUIRE ${micro}/mav0/cam0/data.csv REGEX "dkvins run: 2 frames"
                COMMAND sh -c "DKVINS_TORCH_PLUGIN=${cli_dir}/no_such_dir/libdkvins_torch.so ${dk} run --dataset ${micro} --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml --out ${cli_dir}/klt_no_plugin --overwrite --quiet --max-frames 2")

# --- the real micro slice with other calibrations of its cameras: Basalt's double-sphere JSON,
# and the same numbers as Kalibr's ds-none camchain + imu.yaml (instead of its sensor.yaml files)
set(basalt ${PROJECT_SOURCE_DIR}/../shared/data/calibrations/basalt)
file(WRITE ${cli_dir}/euroc_ds_camchain.yaml "cam0:
  T_cam_imu:
  - [0.014883169612, 0.999670680003, -0.020905090389, 0.069273333579]
  - [-0.999889070175, 0.014892081222, 0.000270667911, -0.015747674792]
  - [0.000581899078, 0.020898742995, 0.999781428081, -0.003687501482]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: ds
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [-0.240957394218, 0.566996899163, 349.756002305041, 348.724542299770, 365.894407625901, 249.329955657087]
  resolution: [752, 480]
  timeshift_cam_imu: 0.0
cam1:
  T_cam_imu:
  - [0.012740190445, 0.999681510308, -0.021784524244, -0.040988626726]
  - [-0.999802992496, 0.013067316140, 0.014940597215, -0.015657841275]
  - [0.015220504054, 0.021589886476, 0.999651045645, -0.003823186938]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: ds
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [-0.213008353848, 0.576700862504, 361.671388380053, 360.585649368930, 379.408183940809, 255.977296852204]
  resolution: [752, 480]
")
file(WRITE ${cli_dir}/euroc_imu.yaml "imu0:
  accelerometer_noise_density: 0.016
  accelerometer_random_walk: 0.001
  gyroscope_noise_density: 0.000282
  gyroscope_random_walk: 0.0001
  update_rate: 200.0
")
dkvins_cli_test(run_micro_with_basalt_double_sphere_json EXIT 0 REQUIRE ${basalt}/euroc_ds_calib.json TIMEOUT 300
                REGEX "dkvins run: 30 frames.*calibration: Basalt [^\n]*euroc_ds_calib.json"
                COMMAND ${dk} run --dataset ${micro} --calib ${basalt}/euroc_ds_calib.json
                        --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml --out ${cli_dir}/micro_basalt_ds
                        --overwrite --no-progress --max-frames 30)
dkvins_cli_test(run_micro_with_kalibr_ds_camchain EXIT 0 REQUIRE ${micro}/mav0/cam0/data.csv TIMEOUT 300
                REGEX "dkvins run: 30 frames.*calibration: Kalibr [^\n]*euroc_ds_camchain.yaml \\+ [^\n]*euroc_imu.yaml"
                COMMAND ${dk} run --dataset ${micro} --calib ${cli_dir}/euroc_ds_camchain.yaml --imu ${cli_dir}/euroc_imu.yaml
                        --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml --out ${cli_dir}/micro_kalibr_ds
                        --overwrite --no-progress --max-frames 30)
dkvins_cli_test(kalibr_camchain_needs_imu_yaml EXIT 2 SHORT_ERROR REQUIRE ${micro}/mav0/cam0/data.csv
                REGEX "dkvins: error: --calib [^ ]*euroc_ds_camchain.yaml is a Kalibr camchain: the IMU's noise needs --imu imu.yaml"
                COMMAND ${dk} run --dataset ${micro} --calib ${cli_dir}/euroc_ds_camchain.yaml
                        --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml --out ${cli_dir}/micro_kalibr_noimu --overwrite)

# --- eval: several estimates in one table and one plot, rotation in degrees, clear input errors
set(evref ${PROJECT_SOURCE_DIR}/../shared/data/eval_reference)
set(scene_gt ${scene}/mav0/state_groundtruth_estimate0/data.csv)
dkvins_cli_test(eval_two_estimates_one_table_one_plot EXIT 0 REQUIRE ${evref}/V102.txt
                REGEX "metric +rmse.*\nATE +0\\.091727[0-9]* .* 798  V102.txt\nATE +0\\.000000 .* V102_groundtruth.csv\nRPE .*ATE_deg +2\\.71677[0-9]* .*V102.txt.*RPE_deg +0\\.35761[0-9]* .*wrote [^ ]*eval2.json\nwrote [^ ]*eval2.png"
                COMMAND ${dk} eval --est ${evref}/V102.txt ${evref}/V102_groundtruth.csv --gt ${evref}/V102_groundtruth.csv
                        --json ${cli_dir}/eval2.json --plot ${cli_dir}/eval2.png)
dkvins_cli_test(eval_folder EXIT 2 SHORT_ERROR REGEX "dkvins: error: --est [^ ]*sim_scene: is a folder, expected a trajectory file"
                COMMAND ${dk} eval --est ${scene} --gt ${scene_gt})
dkvins_cli_test(eval_no_overlap EXIT 2 SHORT_ERROR
                REGEX "dkvins: error: --est [^ ]*far_gt.tum \\(1000000.000 .. 1000001.000 s\\) and --gt [^ ]*data.csv \\([0-9.]+ .. [0-9.]+ s\\) do not overlap in time"
                COMMAND ${dk} eval --est ${cli_dir}/far_gt.tum --gt ${scene_gt})
file(WRITE ${cli_dir}/not_a_trajectory.txt "hello world\nthis is text\n")
dkvins_cli_test(eval_not_a_trajectory EXIT 2 SHORT_ERROR REGEX "dkvins: error: --est [^ ]*not_a_trajectory.txt"
                COMMAND ${dk} eval --est ${cli_dir}/not_a_trajectory.txt --gt ${scene_gt})

# --- viewer: options need --viewer; `view` names a folder that is not a run
dkvins_cli_test(viewer_port_needs_viewer EXIT 2 SHORT_ERROR NO_FIXTURE REGEX "dkvins: error: --viewer-port: needs --viewer"
                COMMAND ${dk} run --dataset ${cli_dir}/nowhere --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu.yaml
                        --out ${cli_dir}/viewer_out --viewer-port 9000)
dkvins_cli_test(view_refuses_a_folder_without_a_run EXIT 2 SHORT_ERROR NO_FIXTURE
                REGEX "dkvins: error: [^ ]*/viewer_empty: no trajectory.tum with poses"
                COMMAND sh -c "mkdir -p ${cli_dir}/viewer_empty && ${dk} view ${cli_dir}/viewer_empty --port 0")
