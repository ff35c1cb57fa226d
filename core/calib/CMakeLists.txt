# saccade_calib: chessboard detection, stereo calibration and its quality measures, and a renderer
# of chessboard views through a distorted pinhole camera (for tests and the tool's self-check).
add_library(saccade_calib STATIC board.cpp board_render.cpp head_calib.cpp stereo_calib.cpp)
target_include_directories(saccade_calib PUBLIC ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_calib PUBLIC opencv_core saccade_geometry PRIVATE opencv_imgproc opencv_calib3d)
saccade_warnings(saccade_calib)
