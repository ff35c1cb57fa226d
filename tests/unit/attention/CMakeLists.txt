saccade_add_test(test_attention SOURCES
  test_config.cpp
  test_contributions.cpp
  test_kalman.cpp
  test_object_map.cpp
  test_scene.cpp
  LIBS saccade_attention opencv_imgproc opencv_imgcodecs yaml-cpp LABELS unit)
