saccade_add_test(test_daemon_unit SOURCES test_workers.cpp test_engine_params.cpp test_faults.cpp test_output_dir.cpp test_recovery.cpp test_recovery_decisions.cpp test_strategy_names.cpp test_config_params.cpp test_config_schema.cpp test_webcam.cpp test_live_stream.cpp LIBS saccade_daemon opencv_imgcodecs opencv_imgproc)
# The operator's pictures and the Prometheus metrics (issue 16).
saccade_add_test(test_metrics SOURCES test_metrics.cpp LIBS saccade_daemon)
if(TARGET saccade_search AND TARGET saccade_verify AND TARGET saccade_sim)
  saccade_add_test(test_pictures SOURCES test_pictures.cpp LIBS saccade_daemon opencv_imgproc)
  # Recording and replay (docs/recording.md).
  saccade_add_test(test_recorder SOURCES test_recorder.cpp LIBS saccade_daemon opencv_imgcodecs)
  # The command methods' errors: the codes the clients see (issue 28, one error convention).
  saccade_add_test(test_engine_errors SOURCES test_engine_errors.cpp LIBS saccade_daemon)
endif()
if(TARGET saccade_calib)
  saccade_add_test(test_daemon_config_rectification SOURCES test_config_rectification.cpp
    LIBS saccade_daemon saccade_calib saccade_camera)
endif()
# saccade-foxglove's channels and message frames (docs/live-view.md).
if(TARGET saccade-foxglove)
  find_package(Boost 1.74 REQUIRED)
  saccade_add_test(test_foxglove SOURCES test_foxglove.cpp ${PROJECT_SOURCE_DIR}/tools/saccade-foxglove/channels.cpp
    ${PROJECT_SOURCE_DIR}/tools/saccade-foxglove/server.cpp LIBS nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
  target_include_directories(test_foxglove PRIVATE ${PROJECT_SOURCE_DIR}/tools/saccade-foxglove)
endif()
