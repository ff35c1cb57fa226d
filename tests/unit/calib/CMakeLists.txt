saccade_add_test(test_calib SOURCES test_stereo_calib.cpp test_rendered_calib.cpp test_head_calib.cpp
  LIBS saccade_calib saccade_geometry opencv_calib3d opencv_imgproc opencv_imgcodecs)
# The tool end to end on the 13 sample pairs: the report and the YAML block.
if(TARGET saccade-calib)
  add_test(NAME SaccadeCalib.StereoOnTheSamplePairs
    COMMAND saccade-calib stereo --list ${SACCADE_DATA_DIR}/calibration/stereo_calib.xml --square 0.025
            -o ${CMAKE_CURRENT_BINARY_DIR}/stereo.yaml)
  set_tests_properties(SaccadeCalib.StereoOnTheSamplePairs PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "13 of 13 pairs, 9x6 board, square 0.025; outliers left out: corners [0-9]+, pairs 0; reprojection RMS 0\\.[0-4]")
  # Issue 29: the baseline in squares beside metres, so that --square 1 (a size not known) reads right.
  add_test(NAME SaccadeCalib.StereoBaselineInSquaresAndMetres
    COMMAND saccade-calib stereo --list ${SACCADE_DATA_DIR}/calibration/stereo_calib.xml --square 1
            -o ${CMAKE_CURRENT_BINARY_DIR}/stereo-squares.yaml)
  set_tests_properties(SaccadeCalib.StereoBaselineInSquaresAndMetres PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "baseline 3\\.31[0-9]* squares = 3\\.31[0-9]* m \\(at --square 1 m\\)")
endif()
# saccade-calib head on the simulated world: the tool, the block it writes, and a search aimed
# with it (tests/scenes/calib).
if(TARGET saccade-calib AND TARGET saccaded)
  saccade_add_test(test_head_tool SOURCES test_head_tool.cpp LIBS saccade_daemon saccade_sim)
  add_dependencies(test_head_tool saccade-calib saccaded)
endif()
# saccade-calib stereo --capture over the V4L2 driver and the simulated kernel.
if(TARGET saccade_calib_capture)
  saccade_add_test(test_capture SOURCES test_capture.cpp
    LIBS saccade_calib_capture saccade_daemon saccade_camera_fake saccade_calib opencv_calib3d opencv_imgproc opencv_imgcodecs)
endif()
# The tool's --capture end to end on saccaded's configuration of the simulated world: its wide
# pair sees boards that never move, so at most one pose is kept and the tool says what it saw.
if(TARGET saccade-calib)
  add_test(NAME SaccadeCalib.CaptureSaysWhatItSawWhenTheBoardNeverMoves
    COMMAND saccade-calib stereo -c ${SACCADE_SOURCE_DIR}/tests/scenes/calib/head-off-sim.yaml --capture 3
            --save ${CMAKE_CURRENT_BINARY_DIR}/capture --board 5x4 --square 0.04 --capture-timeout 4)
  set_tests_properties(SaccadeCalib.CaptureSaysWhatItSawWhenTheBoardNeverMoves PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "capture: [01] of 3 pairs kept from [0-9]+ grabbed: the board was in both images in [0-9]+")
endif()
# Bad usage is exit 64 (EX_USAGE), as the tool documents, not CLI11's own codes.
if(TARGET saccade-calib)
  add_test(NAME SaccadeCalib.BadUsageExits64
    COMMAND sh -c "$<TARGET_FILE:saccade-calib> stereo --capture 3 --square 0.04; test $? -eq 64")
  set_tests_properties(SaccadeCalib.BadUsageExits64 PROPERTIES LABELS unit)
endif()
