file(GLOB frontend_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dkvins_module(frontend SOURCES ${frontend_sources} DEPS dkvins_core dkvins_camera dkvins_learned opencv_core opencv_imgproc opencv_features2d opencv_video opencv_calib3d)
# The corner scores (and the detector's distances) must round as OpenCV's do: no fused
# multiply-add (-march with FMA would allow it); sqrt without errno, so that the loops vectorize
# (the results are IEEE's either way).
set_source_files_properties(min_eigen_val.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno")
set_source_files_properties(masked_corners.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
