saccade_add_test(test_daemon_unit SOURCES test_workers.cpp test_engine_params.cpp test_faults.cpp test_output_dir.cpp test_recovery.cpp test_strategy_names.cpp LIBS saccade_daemon opencv_imgcodecs opencv_imgproc)
if(TARGET saccade_calib)
  saccade_add_test(test_daemon_config_rectification SOURCES test_config_rectification.cpp
    LIBS saccade_daemon saccade_calib saccade_camera)
endif()
