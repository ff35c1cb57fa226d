# Each cmd_*.cpp registers its own subcommands (see registry.h).
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(saccade-bench main.cpp ${bench_sources})
target_include_directories(saccade-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(saccade-bench PRIVATE saccade_core saccade_drivers CLI11::CLI11
  nlohmann_json::nlohmann_json ${OpenCV_LIBS})
if(TARGET opencv_saliency)
  target_link_libraries(saccade-bench PRIVATE opencv_saliency)
  target_compile_definitions(saccade-bench PRIVATE SACCADE_HAVE_OPENCV_SALIENCY=1)
endif()
target_compile_definitions(saccade-bench PRIVATE SACCADE_DATA_DIR="${SACCADE_DATA_DIR}"
  SACCADE_SOURCE_DIR="${SACCADE_SOURCE_DIR}")
saccade_warnings(saccade-bench)
install(TARGETS saccade-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
