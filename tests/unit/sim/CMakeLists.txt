saccade_add_test(test_sim SOURCES test_ptu_model.cpp test_robot_base.cpp test_scene.cpp test_world.cpp test_sim_ptu.cpp
  LIBS saccade_sim saccade_geometry opencv_imgproc opencv_imgcodecs)
