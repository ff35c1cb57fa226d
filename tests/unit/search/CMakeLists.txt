saccade_add_test(test_search SOURCES test_search.cpp test_coverage.cpp
  LIBS saccade_search opencv_imgcodecs opencv_imgproc LABELS unit)
