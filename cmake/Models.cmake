# `models`: exports the learned models to TorchScript (+ ONNX) into ${CMAKE_BINARY_DIR}/models
# with the exporters of tools/models (Debian's /usr/bin/python3 with torch and onnx). Each
# exporter reruns only when a script of tools/models changes. The target is part of ALL only
# when ../shared/models and at least one exporter exist, so the build works without them.
#   XFeat, LighterGlue-XFeat, ALIKED t16/n16/n32: real weights from ../shared/models.
#   DISK and LightGlue-{disk,aliked,superpoint}: random weights in the official layouts (for
#   tests; scripts/fetch_models.sh gets the real weights on a machine with internet access).
set(DKVINS_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch, onnx and numpy (Debian packages)")
set(DKVINS_MODEL_OUT ${CMAKE_BINARY_DIR}/models)
set(DKVINS_SHARED_MODELS ${PROJECT_SOURCE_DIR}/../shared/models)
file(GLOB dkvins_model_scripts CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/models/*.py)
set(dkvins_model_outputs "")

# dkvins_export_model(SCRIPT export_x.py OUTPUTS a.pt b.pt [ARGS ...])
function(dkvins_export_model)
  cmake_parse_arguments(E "" "SCRIPT" "OUTPUTS;ARGS" ${ARGN})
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
    DEPENDS ${dkvins_model_scripts}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    COMMENT "Exporting ${E_SCRIPT} -> models/"
    VERBATIM)
  set(dkvins_model_outputs ${dkvins_model_outputs} ${E_OUTPUTS} PARENT_SCOPE)
endfunction()

dkvins_export_model(SCRIPT export_xfeat.py OUTPUTS xfeat.pt)
dkvins_export_model(SCRIPT export_lightglue.py OUTPUTS lighterglue-xfeat.pt lightglue-disk.pt lightglue-aliked.pt
                    lightglue-superpoint.pt)
dkvins_export_model(SCRIPT export_aliked.py OUTPUTS aliked-t16.pt aliked-n16.pt aliked-n32.pt)
dkvins_export_model(SCRIPT export_disk.py OUTPUTS disk-random.pt)
# Reference outputs of the Python models for the C++ parity tests (tests/learned).
dkvins_export_model(SCRIPT reference_outputs.py OUTPUTS xfeat_ref.bin ARGS --models ${DKVINS_MODEL_OUT})

set(dkvins_models_all "")
if(EXISTS ${DKVINS_SHARED_MODELS} AND dkvins_model_outputs)
  set(dkvins_models_all ALL)
endif()
add_custom_target(models ${dkvins_models_all} DEPENDS ${dkvins_model_outputs})
