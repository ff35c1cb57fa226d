# saccadectl: the control client of saccaded (docs/protocol.md).
add_executable(saccadectl main.cpp)
target_link_libraries(saccadectl PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)
# daemon/control/fd_passing.h and core/common/printable.h: header-only.
target_include_directories(saccadectl PRIVATE ${PROJECT_SOURCE_DIR}/daemon ${PROJECT_SOURCE_DIR}/core)
target_compile_definitions(saccadectl PRIVATE SACCADE_VERSION="${PROJECT_VERSION}")
saccade_warnings(saccadectl)
install(TARGETS saccadectl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
