# saccadectl: the control client of saccaded (docs/protocol.md).
add_executable(saccadectl main.cpp)
target_link_libraries(saccadectl PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)
saccade_warnings(saccadectl)
install(TARGETS saccadectl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
