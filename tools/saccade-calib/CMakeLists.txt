# saccade-calib: calibration of the head (docs/calibration.md). `stereo`: the wide pair from
# chessboard images (files, or taken live from the configured cameras: capture.cpp), written as the
# daemon's camera.rectification. `head`: the telephoto's and the PTU's place in the head, driving
# saccaded's own devices (daemon/devices/devices.h). `board`: a board to print.
add_library(saccade_calib_capture STATIC capture.cpp)
target_include_directories(saccade_calib_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(saccade_calib_capture PUBLIC saccade_calib saccade_daemon PRIVATE opencv_imgproc opencv_imgcodecs)
saccade_warnings(saccade_calib_capture)
add_executable(saccade-calib main.cpp head.cpp head_rig.cpp)
target_link_libraries(saccade-calib PRIVATE saccade_calib_capture saccade_calib saccade_camera saccade_daemon CLI11::CLI11
  nlohmann_json::nlohmann_json opencv_calib3d opencv_imgproc opencv_imgcodecs)
saccade_warnings(saccade-calib)
install(TARGETS saccade-calib RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
