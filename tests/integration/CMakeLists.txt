# Integration tests: the real saccaded and saccadectl binaries over a temporary socket.
saccade_add_test(test_daemon_integration
  SOURCES test_daemon.cpp test_daemon_search.cpp test_hostile.cpp test_hostile_resources.cpp test_hostile_inputs.cpp test_saccadectl.cpp test_operator.cpp test_record.cpp
    daemon_harness.cpp
  LIBS nlohmann_json::nlohmann_json Threads::Threads opencv_imgcodecs opencv_imgproc opencv_core
  LABELS integration)
add_dependencies(test_daemon_integration saccaded saccadectl)

# The hostile suite of tools/hostile_clients.py against a daemon of its own, with its descriptors,
# temporary folder, peak RSS and log checked around it (issue 27; tools/hostile_ci.py).
add_test(NAME hostile_clients_suite
  COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/hostile_ci.py --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
    --source ${PROJECT_SOURCE_DIR} --seconds 8)
set_tests_properties(hostile_clients_suite PROPERTIES LABELS integration TIMEOUT 300 COST 17)

add_test(NAME systemd_units_verify_and_security
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify_units.sh ${PROJECT_SOURCE_DIR} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
set_tests_properties(systemd_units_verify_and_security PROPERTIES SKIP_RETURN_CODE 77 LABELS integration)

# Fault injection through the real daemon (faults: section).
saccade_add_test(test_faults_integration
  SOURCES test_faults.cpp daemon_harness.cpp
  LIBS nlohmann_json::nlohmann_json Threads::Threads
  LABELS integration)
add_dependencies(test_faults_integration saccaded)

# The hardware engine: robot.yaml, V4L2 without cameras, Modbus TCP against saccade-ptu-sim, the
# external robot base.
saccade_add_test(test_hardware_integration
  SOURCES test_hardware.cpp test_robot_path.cpp daemon_harness.cpp
  LIBS nlohmann_json::nlohmann_json Threads::Threads
  LABELS integration
  COST 8)
add_dependencies(test_hardware_integration saccaded saccadectl saccade-ptu-sim)

# The search targets of issue 6 through the real saccade-bench (virtual clock).
if(TARGET saccade-bench AND TARGET saccade_search AND TARGET saccade_sim)
  saccade_add_test(test_search_quality
    SOURCES test_search_quality.cpp test_engine_parity.cpp daemon_harness.cpp
    LIBS nlohmann_json::nlohmann_json Threads::Threads
    LABELS integration
    COST 20)
  add_dependencies(test_search_quality saccade-bench saccaded saccadectl)
  # Recording and replay (docs/recording.md): a simulated search recorded, replayed to the same
  # fixation log, and read by python3-rosbag.
  # A script is no target, so CTest does not put CMAKE_CROSSCOMPILING_EMULATOR (the tsan preset's
  # "taskset -c 0", tests/sanitizers/tsan.supp says why) in front of it: do it here, for the
  # saccade-bench runs inside.
  set(_rec ${CMAKE_CROSSCOMPILING_EMULATOR} ${CMAKE_CURRENT_SOURCE_DIR}/recording.sh)
  set(_rec_out ${CMAKE_CURRENT_BINARY_DIR}/recording)
  add_test(NAME recording_make COMMAND ${_rec} make ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR} ${_rec_out})
  add_test(NAME recording_replay_round_trip
    COMMAND ${_rec} replay ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR} ${_rec_out})
  add_test(NAME recording_read_by_python_rosbag
    COMMAND ${_rec} python ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR} ${_rec_out})
  add_test(NAME recording_replay_names_what_is_missing
    COMMAND ${_rec} gap ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR} ${_rec_out})
  add_test(NAME recording_clean COMMAND ${_rec} clean ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${PROJECT_SOURCE_DIR} ${_rec_out})
  set_tests_properties(recording_make PROPERTIES FIXTURES_SETUP recording LABELS integration COST 15)
  set_tests_properties(recording_clean PROPERTIES FIXTURES_CLEANUP recording LABELS integration)
  set_tests_properties(recording_replay_round_trip recording_read_by_python_rosbag recording_replay_names_what_is_missing
    PROPERTIES FIXTURES_REQUIRED recording LABELS integration)
endif()

# The harness passes descriptors as saccadectl does (daemon/control/fd_passing.h, header-only).
foreach(t test_daemon_integration test_faults_integration test_hardware_integration test_search_quality)
  if(TARGET ${t})
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/daemon)
  endif()
endforeach()

# The live view (docs/live-view.md): saccaded's `live` stream through saccade-foxglove to a real
# Foxglove WebSocket client (Debian's python3-websockets), replay included; skipped (77) without it.
if(TARGET saccade-foxglove AND TARGET saccade_search)
  add_test(NAME live_view_foxglove
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/live_view.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
      ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/live_view)
  set_tests_properties(live_view_foxglove PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS integration COST 30)
endif()

# Issue 29, point 6: `saccaded --check-config` on a simulated configuration prints its verdict on
# stdout and nothing else (the engine's log while it is built goes to stderr).
add_test(NAME saccaded_check_config_stdout_is_the_verdict
  COMMAND sh -c "$<TARGET_FILE:saccaded> --check-config --config ${PROJECT_SOURCE_DIR}/config/sim.yaml 2>/dev/null")
set_tests_properties(saccaded_check_config_stdout_is_the_verdict PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "sim\\.yaml: configuration is valid" FAIL_REGULAR_EXPRESSION "\\[(info|warning|debug|error)\\]")
