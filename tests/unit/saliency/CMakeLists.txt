saccade_add_test(test_saliency SOURCES test_saliency.cpp test_weights.cpp
  LIBS saccade_saliency opencv_imgproc opencv_imgcodecs LABELS unit)
