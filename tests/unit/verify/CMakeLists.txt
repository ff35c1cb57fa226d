saccade_add_test(test_verify SOURCES test_verifier.cpp test_image_decode.cpp test_geometry_check.cpp test_locator.cpp test_appearance.cpp
  LIBS saccade_verify opencv_imgcodecs opencv_imgproc opencv_core)
