# The default loop-closure vocabulary, built by the build (target `vocab_default`, in ALL):
#   <build>/vocab/sim_scene        `dkvins sim`, 3 s, seed 11 (also the "other scene" of the loop tests)
#   <build>/vocab/orb_default.bin  `dkvins vocab build --frontend klt --k 10 --levels 4` on the real
#                                  micro EuRoC slice (../shared/data/euroc_v101_micro) when present,
#                                  plus the simulated scene
# dkvins finds it next to its executable (<exe dir>/vocab/orb_default.bin), so `dkvins demo` and
# every run after `bash scripts/build.sh` have loop closure. L=4 (~9k words) rather than 5: the
# micro slice is the MAV standing still and deeper trees only split image noise (docs/loop.md).
# Built once per build tree (delete build/vocab to redo it); it depends on the vocabulary code.
set(DKVINS_VOCAB_DIR ${PROJECT_BINARY_DIR}/vocab)
set(DKVINS_DEFAULT_VOCAB ${DKVINS_VOCAB_DIR}/orb_default.bin)
set(_vocab_datasets ${DKVINS_VOCAB_DIR}/sim_scene)
set(_micro ${PROJECT_SOURCE_DIR}/../shared/data/euroc_v101_micro)
if(EXISTS ${_micro}/mav0/cam0/data.csv)
  list(PREPEND _vocab_datasets ${_micro})
endif()
file(GLOB _vocab_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/loop/vocabulary*.cpp)
add_custom_command(
  OUTPUT ${DKVINS_DEFAULT_VOCAB}
  COMMAND $<TARGET_FILE:dkvins> sim --out ${DKVINS_VOCAB_DIR}/sim_scene --trajectory easy --duration 3 --seed 11 --quiet
  COMMAND $<TARGET_FILE:dkvins> --log-level warn vocab build --dataset ${_vocab_datasets} --frontend klt
          --k 10 --levels 4 --seed 1 --out ${DKVINS_DEFAULT_VOCAB}
  DEPENDS ${_vocab_sources}
  COMMENT "Building the default loop-closure vocabulary ${DKVINS_DEFAULT_VOCAB}"
  VERBATIM)
add_custom_target(vocab_default ALL DEPENDS ${DKVINS_DEFAULT_VOCAB})
add_dependencies(vocab_default dkvins)

# The ALIKED-t16 vocabulary of configs/euroc/stereo_imu_aliked_t16.yaml (not in ALL: minutes of
# ALIKED inference on a CPU): `cmake --build build --target vocab_aliked_t16`.
set(_t16_datasets ${DKVINS_VOCAB_DIR}/easy_seed1)
if(EXISTS ${_micro}/mav0/cam0/data.csv)
  list(APPEND _t16_datasets ${_micro})
endif()
add_custom_target(vocab_aliked_t16
  COMMAND $<TARGET_FILE:dkvins> sim --out ${DKVINS_VOCAB_DIR}/easy_seed1 --trajectory easy --duration 40 --seed 1 --quiet
  COMMAND $<TARGET_FILE:dkvins> vocab build --config ${PROJECT_SOURCE_DIR}/configs/euroc/stereo_imu_aliked_t16.yaml
          --dataset ${_t16_datasets} --every 8
          --k 10 --levels 4 --seed 1 --out ${DKVINS_VOCAB_DIR}/aliked_t16.bin
  COMMENT "Building the ALIKED-t16 loop-closure vocabulary ${DKVINS_VOCAB_DIR}/aliked_t16.bin"
  VERBATIM)
add_dependencies(vocab_aliked_t16 dkvins models)
