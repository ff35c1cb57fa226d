add_library(saccade_geometry STATIC camera.cpp pan_tilt.cpp stereo_match.cpp)
target_include_directories(saccade_geometry PUBLIC ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_geometry PUBLIC Eigen3::Eigen opencv_core PRIVATE opencv_imgproc)
saccade_warnings(saccade_geometry)
