# The simulated world, and its PTU and base behind the pantilt interfaces (sim_ptu, sim_base).
add_library(saccade_sim STATIC ptu_model.cpp robot_base.cpp scene.cpp world.cpp sim_ptu.cpp sim_base.cpp)
target_include_directories(saccade_sim PUBLIC ${PROJECT_SOURCE_DIR}/drivers)
target_link_libraries(saccade_sim PUBLIC saccade_geometry saccade_pantilt opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs yaml-cpp)
saccade_warnings(saccade_sim)

# saccade_sim_devices: the simulated world behind the device interfaces of hal/ (SimWide, SimTele,
# the scene's head geometry and task).
add_library(saccade_sim_devices STATIC sim_sources.cpp)
target_link_libraries(saccade_sim_devices PUBLIC saccade_sim saccade_hal PRIVATE nlohmann_json::nlohmann_json)
saccade_warnings(saccade_sim_devices)
