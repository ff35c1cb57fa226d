# saccaded. Everything but main.cpp is a library so that tests can link the pieces.
add_library(saccade_daemon STATIC
  ${CMAKE_CURRENT_LIST_DIR}/config.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config_json.cpp
  ${CMAKE_CURRENT_LIST_DIR}/control_server.cpp
  ${CMAKE_CURRENT_LIST_DIR}/controller.cpp
  ${CMAKE_CURRENT_LIST_DIR}/engine_factory.cpp
  ${CMAKE_CURRENT_LIST_DIR}/logging.cpp
  ${CMAKE_CURRENT_LIST_DIR}/notify.cpp
  ${CMAKE_CURRENT_LIST_DIR}/protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/workers.cpp)
target_include_directories(saccade_daemon PUBLIC ${CMAKE_CURRENT_LIST_DIR} ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_daemon PUBLIC saccade_saliency yaml-cpp nlohmann_json::nlohmann_json spdlog::spdlog
  PkgConfig::SYSTEMD Threads::Threads opencv_core)
target_compile_definitions(saccade_daemon PUBLIC SACCADE_VERSION="${PROJECT_VERSION}")
saccade_warnings(saccade_daemon)

add_executable(saccaded ${CMAKE_CURRENT_LIST_DIR}/main.cpp)
target_link_libraries(saccaded PRIVATE saccade_daemon CLI11::CLI11)
target_compile_definitions(saccaded PRIVATE
  SACCADE_DEFAULT_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/saccade/sim.yaml"
  SACCADE_SOURCE_CONFIG="${PROJECT_SOURCE_DIR}/config/sim.yaml")
saccade_warnings(saccaded)

install(TARGETS saccaded RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
