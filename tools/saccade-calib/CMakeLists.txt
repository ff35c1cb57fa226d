# saccade-calib: calibration of the head (docs/calibration.md). `stereo`: the wide pair from
# chessboard images, written as the daemon's camera.rectification.
add_executable(saccade-calib main.cpp)
target_link_libraries(saccade-calib PRIVATE saccade_calib saccade_camera CLI11::CLI11 nlohmann_json::nlohmann_json
  opencv_calib3d opencv_imgproc opencv_imgcodecs)
saccade_warnings(saccade-calib)
install(TARGETS saccade-calib RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
