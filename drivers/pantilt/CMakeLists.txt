# saccade_pantilt: the PTU contract and its drivers (CANopen CiA 402, Modbus), the stabilisation
# helper and the robot base (the simulated PTU and base are drivers/sim's: pantilt never links
# it). saccade_cia402_sim: a CiA 402 node simulator.
set(pantilt_sources ptu.cpp ptu_base.cpp canopen_master.cpp cia402_drive.cpp canopen_ptu.cpp
  modbus_registers.cpp modbus_ptu.cpp stabiliser.cpp robot_base.cpp ptu_config.cpp)
add_library(saccade_pantilt STATIC ${pantilt_sources})
target_include_directories(saccade_pantilt PUBLIC ${PROJECT_SOURCE_DIR}/drivers ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_pantilt PUBLIC saccade_can PRIVATE PkgConfig::MODBUS yaml-cpp spdlog::spdlog)
saccade_warnings(saccade_pantilt)

add_library(saccade_cia402_sim STATIC cia402_node_sim.cpp)
target_include_directories(saccade_cia402_sim PUBLIC ${PROJECT_SOURCE_DIR}/drivers ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_cia402_sim PUBLIC saccade_can Threads::Threads)
saccade_warnings(saccade_cia402_sim)
