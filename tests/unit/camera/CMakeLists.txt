saccade_add_test(test_camera
  SOURCES test_v4l2_camera.cpp test_camera_faults.cpp test_stereo_grabber.cpp test_mjpeg.cpp
          test_camera_config.cpp test_real_device.cpp
  LIBS saccade_camera_fake saccade_camera saccade_usb opencv_imgcodecs yaml-cpp Threads::Threads)
saccade_add_test(test_usb SOURCES test_usb_reset.cpp LIBS saccade_usb)
if(TARGET saccade_calib)  # the rendered boards of tests/unit/calib
  saccade_add_test(test_camera_rectification SOURCES test_rectification.cpp
    LIBS saccade_camera_fake saccade_camera saccade_calib opencv_calib3d opencv_imgproc opencv_imgcodecs yaml-cpp)
endif()
