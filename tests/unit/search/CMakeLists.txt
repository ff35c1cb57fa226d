saccade_add_test(test_search SOURCES test_search.cpp test_search_evidence.cpp test_search_complete.cpp test_search_lap.cpp test_coverage.cpp
  LIBS saccade_search opencv_imgcodecs opencv_imgproc LABELS unit)
