# `models`: exports the learned models to TorchScript (+ ONNX) into ${CMAKE_BINARY_DIR}/models
# with the exporters of tools/models (Debian's /usr/bin/python3 with torch and onnx). Each
# exporter reruns only when a script of tools/models changes. The target is part of ALL only
# when ../shared/models and at least one exporter exist, so the build works without them.
#   XFeat, LighterGlue-XFeat, ALIKED t16/n16/n32: real weights from ../shared/models.
#   DISK and LightGlue-{disk,aliked,superpoint}: random weights in the official layouts (for
#   tests; scripts/fetch_models.sh gets the real weights on a machine with internet access).
set(DKVINS_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch, onnx and numpy (Debian packages)")
set(DKVINS_MODEL_OUT ${CMAKE_BINARY_DIR}/models)
set(DKVINS_PREBUILT_MODELS "" CACHE PATH
    "Copy the exported models from this folder instead of exporting them (the sanitizer build reuses the Release build's)")
if(DKVINS_PREBUILT_MODELS AND EXISTS ${DKVINS_PREBUILT_MODELS}/xfeat.pt)
  add_custom_target(models ALL
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${DKVINS_PREBUILT_MODELS} ${DKVINS_MODEL_OUT}
    COMMENT "Copying the exported models from ${DKVINS_PREBUILT_MODELS}")
  return()
endif()
set(DKVINS_SHARED_MODELS ${PROJECT_SOURCE_DIR}/../shared/models)
file(GLOB dkvins_model_scripts CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/models/*.py)
set(dkvins_model_outputs "")

# dkvins_export_model(SCRIPT export_x.py OUTPUTS a.pt b.pt [ARGS ...] [DEPENDS files...])
function(dkvins_export_model)
  cmake_parse_arguments(E "" "SCRIPT" "OUTPUTS;ARGS;DEPENDS" ${ARGN})
  set(py ${PROJECT_SOURCE_DIR}/tools/models/${E_SCRIPT})
  if(NOT EXISTS ${py})
    message(STATUS "dkvins: tools/models/${E_SCRIPT} not found, models ${E_OUTPUTS} not exported")
    return()
  endif()
  list(TRANSFORM E_OUTPUTS PREPEND ${DKVINS_MODEL_OUT}/)
  add_custom_command(OUTPUT ${E_OUTPUTS}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${DKVINS_MODEL_OUT}
    COMMAND ${CMAKE_COMMAND} -E env DKVINS_SOURCE_DIR=${PROJECT_SOURCE_DIR}
            ${DKVINS_PYTHON} ${py} --out ${DKVINS_MODEL_OUT} ${E_ARGS}
    DEPENDS ${dkvins_model_scripts} ${E_DEPENDS}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    COMMENT "Exporting ${E_SCRIPT} -> models/"
    VERBATIM)
  set(dkvins_model_outputs ${dkvins_model_outputs} ${E_OUTPUTS} PARENT_SCOPE)
endfunction()

dkvins_export_model(SCRIPT export_xfeat.py OUTPUTS xfeat.pt)
# The L3 graph lacks the heads of adaptive depth/width: they are trained on the real slice's
# images against the frozen network's own output (~1 CPU minute), then exported with it.
if(EXISTS ${PROJECT_SOURCE_DIR}/../shared/data/euroc_v101_micro/mav0/cam0/data)
  dkvins_export_model(SCRIPT train_lighterglue_heads.py OUTPUTS lighterglue-xfeat-heads.pt)
  dkvins_export_model(SCRIPT export_lightglue.py OUTPUTS lighterglue-xfeat.pt
                      DEPENDS ${DKVINS_MODEL_OUT}/lighterglue-xfeat-heads.pt
                      ARGS --layout lighterglue --heads ${DKVINS_MODEL_OUT}/lighterglue-xfeat-heads.pt)
else()
  dkvins_export_model(SCRIPT export_lightglue.py OUTPUTS lighterglue-xfeat.pt ARGS --layout lighterglue)
endif()
foreach(layout disk aliked superpoint)
  dkvins_export_model(SCRIPT export_lightglue.py OUTPUTS lightglue-${layout}-random.pt
                      ARGS --layout ${layout} --random --no-onnx)
endforeach()
dkvins_export_model(SCRIPT export_aliked.py OUTPUTS aliked-t16.pt aliked-n16.pt aliked-n32.pt)
dkvins_export_model(SCRIPT export_disk.py OUTPUTS disk-random.pt ARGS --random)

# Reference outputs of the Python models on the first left image of the real micro slice, for
# the C++ parity tests (tests/learned/real_parity_test.cpp reads the same image).
file(GLOB dkvins_ref_images ${PROJECT_SOURCE_DIR}/../shared/data/euroc_v101_micro/mav0/cam0/data/*.png)
if(dkvins_ref_images AND EXISTS ${PROJECT_SOURCE_DIR}/tools/models/reference_outputs.py)
  list(SORT dkvins_ref_images)
  list(GET dkvins_ref_images 0 dkvins_ref_left)
  string(REPLACE "/cam0/" "/cam1/" dkvins_ref_right ${dkvins_ref_left})
  set(m ${DKVINS_MODEL_OUT})
  foreach(net xfeat aliked-n16)
    if(EXISTS ${PROJECT_SOURCE_DIR}/tools/models/export_${net}.py OR net STREQUAL "aliked-n16")
      dkvins_export_model(SCRIPT reference_outputs.py OUTPUTS ${net}_ref.bin DEPENDS ${m}/${net}.pt
                          ARGS --model ${m}/${net}.pt --image ${dkvins_ref_left} --top-k 1024
                               --score-threshold 0.05 --out ${m}/${net}_ref.bin)
    endif()
  endforeach()
  dkvins_export_model(SCRIPT reference_outputs.py OUTPUTS lighterglue-xfeat_ref.bin
                      DEPENDS ${m}/lighterglue-xfeat.pt ${m}/xfeat.pt
                      ARGS --model ${m}/lighterglue-xfeat.pt --extractor ${m}/xfeat.pt --image ${dkvins_ref_left}
                           --image1 ${dkvins_ref_right} --top-k 512 --out ${m}/lighterglue-xfeat_ref.bin)
endif()

set(dkvins_models_all "")
if(EXISTS ${DKVINS_SHARED_MODELS} AND dkvins_model_outputs)
  set(dkvins_models_all ALL)
endif()
add_custom_target(models ${dkvins_models_all} DEPENDS ${dkvins_model_outputs})
