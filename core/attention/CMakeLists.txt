add_library(saccade_attention STATIC
  contributions.cpp
  kalman.cpp
  object_map.cpp
  params.cpp
  strategy.cpp
  top_down.cpp)
target_include_directories(saccade_attention PUBLIC ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_attention PUBLIC saccade_saliency Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc)
saccade_warnings(saccade_attention)
