add_library(saccade_saliency STATIC saliency.cpp weights.cpp)
target_include_directories(saccade_saliency PUBLIC ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_saliency PUBLIC opencv_core PRIVATE opencv_imgproc)
saccade_warnings(saccade_saliency)
