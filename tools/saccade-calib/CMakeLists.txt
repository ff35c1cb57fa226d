# saccade-calib: calibration of the head (docs/calibration.md). `stereo`: the wide pair from
# chessboard images, written as the daemon's camera.rectification. `head`: the telephoto's and the PTU's
# place in the head, driving saccaded's own devices (daemon/devices.h). `board`: a board to print.
add_executable(saccade-calib main.cpp head.cpp head_rig.cpp)
target_link_libraries(saccade-calib PRIVATE saccade_calib saccade_camera saccade_daemon CLI11::CLI11 nlohmann_json::nlohmann_json
  opencv_calib3d opencv_imgproc opencv_imgcodecs)
saccade_warnings(saccade-calib)
install(TARGETS saccade-calib RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
