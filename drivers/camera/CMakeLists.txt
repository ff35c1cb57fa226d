# saccade_camera: V4L2 capture (mmap streaming, MJPEG/YUYV decoding, recovery), the FrameSource
# interface, the stereo grabber and its rectification (camera.rectification). saccade_camera_fake:
# the fake V4L2 kernel for tests and bench.
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)

add_library(saccade_camera STATIC
  camera_config.cpp camera_yaml.cpp frame_source.cpp mjpeg_decoder.cpp rectifier.cpp stereo_grabber.cpp syscalls.cpp
  v4l2_camera.cpp)
target_include_directories(saccade_camera PUBLIC ${PROJECT_SOURCE_DIR}/drivers ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_camera PUBLIC opencv_core opencv_imgproc saccade_usb
  PRIVATE opencv_calib3d PkgConfig::TURBOJPEG yaml-cpp)
saccade_warnings(saccade_camera)

add_library(saccade_camera_fake STATIC fake_kernel.cpp)
target_link_libraries(saccade_camera_fake PUBLIC saccade_camera PRIVATE opencv_imgcodecs)
saccade_warnings(saccade_camera_fake)

# saccade_camera_devices: the cameras behind the device interfaces of hal/ (V4L2Wide, V4L2Tele, the
# webcam's wide pair and virtual telephoto).
add_library(saccade_camera_devices STATIC v4l2_sources.cpp webcam.cpp)
target_link_libraries(saccade_camera_devices PUBLIC saccade_camera saccade_hal PRIVATE nlohmann_json::nlohmann_json)
saccade_warnings(saccade_camera_devices)
