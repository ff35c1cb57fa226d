# saccaded. Everything but main.cpp is a library so that tests can link the pieces.
add_library(saccade_daemon STATIC
  ${CMAKE_CURRENT_LIST_DIR}/config.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config_json.cpp
  ${CMAKE_CURRENT_LIST_DIR}/control_server.cpp
  ${CMAKE_CURRENT_LIST_DIR}/controller.cpp
  ${CMAKE_CURRENT_LIST_DIR}/engine_factory.cpp
  ${CMAKE_CURRENT_LIST_DIR}/faults.cpp
  ${CMAKE_CURRENT_LIST_DIR}/logging.cpp
  ${CMAKE_CURRENT_LIST_DIR}/metrics.cpp
  ${CMAKE_CURRENT_LIST_DIR}/notify.cpp
  ${CMAKE_CURRENT_LIST_DIR}/output_dir.cpp
  ${CMAKE_CURRENT_LIST_DIR}/protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/workers.cpp)
target_include_directories(saccade_daemon PUBLIC ${CMAKE_CURRENT_LIST_DIR} ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_daemon PUBLIC saccade_saliency yaml-cpp nlohmann_json::nlohmann_json spdlog::spdlog
  PkgConfig::SYSTEMD Threads::Threads opencv_core)
target_compile_definitions(saccade_daemon PUBLIC SACCADE_VERSION="${PROJECT_VERSION}")
saccade_warnings(saccade_daemon)
# The camera:, ptu: and base: sections are read by the drivers' own parsers, and the hardware
# engine runs over those drivers.
if(NOT TARGET saccade_camera OR NOT TARGET saccade_pantilt)
  message(FATAL_ERROR "saccaded needs drivers/camera and drivers/pantilt (with SACCADE_ONLY, add camera;pantilt;can;usb;sim)")
endif()
target_link_libraries(saccade_daemon PUBLIC saccade_camera saccade_pantilt)
# The search engine (one, over the device interfaces of devices.h, whether the world is simulated
# or a robot's), where core/search, core/verify and drivers/sim are in the tree; without them
# saccaded still runs and answers `search` with no_engine.
if(TARGET saccade_search AND TARGET saccade_verify AND TARGET saccade_sim)
  target_sources(saccade_daemon PRIVATE ${CMAKE_CURRENT_LIST_DIR}/engine.cpp ${CMAKE_CURRENT_LIST_DIR}/engine_threads.cpp ${CMAKE_CURRENT_LIST_DIR}/engine_bench.cpp ${CMAKE_CURRENT_LIST_DIR}/engine_virtual.cpp
    ${CMAKE_CURRENT_LIST_DIR}/devices.cpp ${CMAKE_CURRENT_LIST_DIR}/recovery.cpp ${CMAKE_CURRENT_LIST_DIR}/search_log.cpp
    ${CMAKE_CURRENT_LIST_DIR}/mock_hardware.cpp ${CMAKE_CURRENT_LIST_DIR}/engine_params.cpp
    ${CMAKE_CURRENT_LIST_DIR}/pictures.cpp ${CMAKE_CURRENT_LIST_DIR}/picture_log.cpp)
  target_link_libraries(saccade_daemon PUBLIC saccade_search saccade_verify saccade_sim opencv_imgproc opencv_imgcodecs
    saccade_camera_fake saccade_cia402_sim)
  target_compile_definitions(saccade_daemon PRIVATE SACCADE_HAVE_SIM_ENGINE=1)
endif()

add_executable(saccaded ${CMAKE_CURRENT_LIST_DIR}/main.cpp)
target_link_libraries(saccaded PRIVATE saccade_daemon CLI11::CLI11)
target_compile_definitions(saccaded PRIVATE
  SACCADE_DEFAULT_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/saccade/sim.yaml"
  SACCADE_SOURCE_CONFIG="${PROJECT_SOURCE_DIR}/config/sim.yaml")
saccade_warnings(saccaded)

install(TARGETS saccaded RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})

# Units, sysusers.d, tmpfiles.d and configuration. The unit files name /usr/sbin and /etc/saccade
# (the packaged layout); other prefixes get their paths substituted at configure time.
set(_units "")
foreach(unit saccaded.service saccaded.socket)
  file(READ ${PROJECT_SOURCE_DIR}/systemd/${unit} _text)
  string(REPLACE "/usr/sbin/saccaded" "${CMAKE_INSTALL_FULL_SBINDIR}/saccaded" _text "${_text}")
  string(REPLACE "/etc/saccade/" "${CMAKE_INSTALL_FULL_SYSCONFDIR}/saccade/" _text "${_text}")
  file(WRITE ${CMAKE_BINARY_DIR}/systemd/${unit} "${_text}")
  list(APPEND _units ${CMAKE_BINARY_DIR}/systemd/${unit})
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/systemd/saccaded.service ${PROJECT_SOURCE_DIR}/systemd/saccaded.socket)
install(FILES ${_units} DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/saccade.sysusers DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/sysusers.d RENAME saccade.conf)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/saccade.tmpfiles DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/tmpfiles.d RENAME saccade.conf)
install(FILES ${PROJECT_SOURCE_DIR}/config/sim.yaml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/saccade)
# The unit's configuration starts as the simulator's; edit it (or copy robot.yaml over it).
install(FILES ${PROJECT_SOURCE_DIR}/config/sim.yaml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/saccade RENAME saccaded.yaml)
foreach(extra robot.yaml scenes)
  if(EXISTS ${PROJECT_SOURCE_DIR}/config/${extra})
    if(IS_DIRECTORY ${PROJECT_SOURCE_DIR}/config/${extra})
      install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/${extra} DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/saccade)
    else()
      install(FILES ${PROJECT_SOURCE_DIR}/config/${extra} DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/saccade)
    endif()
  endif()
endforeach()
