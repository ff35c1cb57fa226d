saccade_add_test(test_search SOURCES test_search.cpp LIBS saccade_search opencv_imgproc LABELS unit)
