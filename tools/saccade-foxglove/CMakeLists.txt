# saccade-foxglove: the live view for Foxglove (docs/live-view.md), a client of saccaded's control
# socket and a Foxglove WebSocket server (Boost.Beast, header-only, from Debian's libboost-dev).
find_package(Boost 1.74 REQUIRED)
add_executable(saccade-foxglove main.cpp channels.cpp server.cpp replay.cpp)
target_link_libraries(saccade-foxglove PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json Boost::headers saccade_bag
  opencv_core opencv_imgcodecs Threads::Threads)
target_compile_definitions(saccade-foxglove PRIVATE SACCADE_VERSION="${PROJECT_VERSION}" BOOST_ASIO_NO_DEPRECATED)
saccade_warnings(saccade-foxglove)
install(TARGETS saccade-foxglove RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
