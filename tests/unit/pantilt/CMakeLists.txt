saccade_add_test(test_pantilt
  SOURCES test_canopen.cpp test_canopen_master.cpp test_modbus.cpp test_ptu_sim_tool.cpp
          test_stabiliser.cpp test_robot_base.cpp test_ptu_config.cpp
          test_modbus_incomplete_reply.cpp test_ptu_sim_conformance.cpp
          test_modbus_link_recovery.cpp test_canopen_node_reset.cpp
  LIBS saccade_pantilt saccade_sim saccade_cia402_sim saccade_ptu_sim_server yaml-cpp)
# test_ptu_sim_tool runs the executable.
add_dependencies(test_pantilt saccade-ptu-sim)
