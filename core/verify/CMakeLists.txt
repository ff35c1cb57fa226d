add_library(saccade_verify STATIC verifier.cpp image_decode.cpp image_prep.cpp locator.cpp appearance.cpp geometry_check.cpp refine.cpp reference.cpp perturb.cpp
  affine_look.cpp)
target_include_directories(saccade_verify PUBLIC ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_verify PUBLIC opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_features2d opencv_calib3d opencv_flann)
saccade_warnings(saccade_verify)
