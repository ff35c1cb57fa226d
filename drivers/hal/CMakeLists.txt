# saccade_hal: the device interfaces (wide and telephoto sources; the PTU, base and clock of
# pantilt, named here), the head-model provider, the world clock and fault injection as
# decorators over any device. The adapters live beside what they adapt (camera/, sim/).
add_library(saccade_hal STATIC clock.cpp faults.cpp head_model.cpp)
target_include_directories(saccade_hal PUBLIC ${PROJECT_SOURCE_DIR}/drivers ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_hal PUBLIC saccade_camera saccade_pantilt saccade_sim saccade_geometry opencv_core
  nlohmann_json::nlohmann_json)
saccade_warnings(saccade_hal)
