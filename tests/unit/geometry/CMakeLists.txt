saccade_add_test(test_geometry SOURCES test_camera.cpp test_pan_tilt.cpp test_stereo_match.cpp
  LIBS saccade_geometry opencv_imgproc)
