file(GLOB map_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dkvins_test(map SOURCES ${map_tests} DEPS dkvins_map opencv_imgcodecs)

# `dkvins map` usage and bad-input errors: exit 2 and one `dkvins: error:` line naming what is wrong.
set(map_cli_dir ${PROJECT_BINARY_DIR}/tests/map/work)
file(MAKE_DIRECTORY ${map_cli_dir}/empty_run)
set(dk $<TARGET_FILE:dkvins>)
dkvins_cli_test(map_needs_run_and_dataset EXIT 2 SHORT_ERROR PREFIX map NO_FIXTURE
                REGEX "dkvins: error: dkvins map: --run and --dataset are required" COMMAND ${dk} map)
dkvins_cli_test(map_bad_poses EXIT 2 SHORT_ERROR PREFIX map NO_FIXTURE
                REGEX "dkvins: error: --poses must be 'auto', 'estimated', 'loop-corrected' or 'ground-truth', not 'odometry'"
                COMMAND ${dk} map --run ${map_cli_dir}/empty_run --dataset ${map_cli_dir} --poses odometry)
dkvins_cli_test(map_bad_refine_poses EXIT 2 SHORT_ERROR PREFIX map NO_FIXTURE
                REGEX "dkvins: error: --refine-poses must be 'auto', 'on' or 'off', not 'yes'"
                COMMAND ${dk} map --run ${map_cli_dir}/empty_run --dataset ${map_cli_dir} --refine-poses yes)
dkvins_cli_test(map_bad_loop_deform EXIT 2 SHORT_ERROR PREFIX map NO_FIXTURE
                REGEX "dkvins: error: --loop-deform must be 'auto', 'seed' or 'observers', not 'rigid'"
                COMMAND ${dk} map --run ${map_cli_dir}/empty_run --dataset ${map_cli_dir} --loop-deform rigid)
dkvins_cli_test(map_missing_dataset EXIT 2 SHORT_ERROR PREFIX map NO_FIXTURE REGEX "dkvins: error: .*nowhere"
                COMMAND ${dk} map --run ${map_cli_dir}/empty_run --dataset ${map_cli_dir}/nowhere)
dkvins_cli_test(map_render_without_map EXIT 2 SHORT_ERROR PREFIX map NO_FIXTURE
                REGEX "dkvins: error: .*empty_run/map_report.json: missing"
                COMMAND ${dk} map render --run ${map_cli_dir}/empty_run --time 1 --png ${map_cli_dir}/x.png)
dkvins_cli_test(map_render_bad_pose EXIT 2 SHORT_ERROR PREFIX map NO_FIXTURE
                REGEX "dkvins: error: --pose must be 7 numbers"
                COMMAND ${dk} map render --run ${PROJECT_SOURCE_DIR}/tests/map/data --pose "1 2 3" --png ${map_cli_dir}/x.png)
# The `map:` block of a run config (the live map): a bad value or an unknown key is exit 2 naming it.
file(WRITE ${map_cli_dir}/unknown_key.yaml "map:\n  enabled: true\n  sclae: 0.5\n")
dkvins_cli_test(map_config_bad_scale EXIT 2 SHORT_ERROR PREFIX map NO_FIXTURE
                REGEX "dkvins: error: .*bad_map.yaml: map: scale must be in .0, 1"
                COMMAND ${dk} run --dataset ${map_cli_dir}/nowhere --config ${PROJECT_SOURCE_DIR}/tests/map/data/bad_map.yaml
                        --out ${map_cli_dir}/out)
dkvins_cli_test(map_config_unknown_key EXIT 2 SHORT_ERROR PREFIX map NO_FIXTURE
                REGEX "dkvins: error: .*unknown_key.yaml: unknown key 'map.sclae'"
                COMMAND ${dk} run --dataset ${map_cli_dir}/nowhere --config ${map_cli_dir}/unknown_key.yaml
                        --out ${map_cli_dir}/out)
