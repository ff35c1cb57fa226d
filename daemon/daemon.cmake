# saccaded. Everything but main.cpp is a library so that tests can link the pieces.
add_library(saccade_daemon STATIC
  ${CMAKE_CURRENT_LIST_DIR}/config/config.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config/config_json.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config/map_reader.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config/schema.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config/schema_daemon.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config/schema_run.cpp
  ${CMAKE_CURRENT_LIST_DIR}/config/schema_search.cpp
  ${CMAKE_CURRENT_LIST_DIR}/control/control_server.cpp
  ${CMAKE_CURRENT_LIST_DIR}/control/control_live.cpp
  ${CMAKE_CURRENT_LIST_DIR}/control/controller.cpp
  ${CMAKE_CURRENT_LIST_DIR}/engine_factory.cpp
  ${CMAKE_CURRENT_LIST_DIR}/engine/faults.cpp
  ${CMAKE_CURRENT_LIST_DIR}/output/live_stream.cpp
  ${CMAKE_CURRENT_LIST_DIR}/output/logging.cpp
  ${CMAKE_CURRENT_LIST_DIR}/output/metrics.cpp
  ${CMAKE_CURRENT_LIST_DIR}/notify.cpp
  ${CMAKE_CURRENT_LIST_DIR}/output/output_dir.cpp
  ${CMAKE_CURRENT_LIST_DIR}/control/protocol.cpp
  ${CMAKE_CURRENT_LIST_DIR}/recording/recorder.cpp
  ${CMAKE_CURRENT_LIST_DIR}/startup_check.cpp
  ${CMAKE_CURRENT_LIST_DIR}/runtime/workers.cpp)
target_include_directories(saccade_daemon PUBLIC ${CMAKE_CURRENT_LIST_DIR} ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(saccade_daemon PUBLIC saccade_saliency yaml-cpp nlohmann_json::nlohmann_json spdlog::spdlog
  PkgConfig::SYSTEMD Threads::Threads opencv_core)
target_compile_definitions(saccade_daemon PUBLIC SACCADE_VERSION="${PROJECT_VERSION}")
saccade_warnings(saccade_daemon)
# The camera:, ptu: and base: sections are read by the drivers' own parsers, and the hardware
# engine runs over those drivers.
if(NOT TARGET saccade_camera OR NOT TARGET saccade_pantilt OR NOT TARGET saccade_hal)
  message(FATAL_ERROR "saccaded needs drivers/camera, drivers/pantilt and drivers/hal (with SACCADE_ONLY, add camera;pantilt;can;usb;sim;hal)")
endif()
target_link_libraries(saccade_daemon PUBLIC saccade_camera saccade_pantilt saccade_hal)
# The search engine (one, over the device interfaces of devices.h, whether the world is simulated
# or a robot's), where core/search, core/verify and drivers/sim are in the tree; without them
# saccaded still runs and answers `search` with no_engine.
if(TARGET saccade_search AND TARGET saccade_verify AND TARGET saccade_sim)
  target_sources(saccade_daemon PRIVATE ${CMAKE_CURRENT_LIST_DIR}/engine/engine.cpp ${CMAKE_CURRENT_LIST_DIR}/engine/engine_threads.cpp ${CMAKE_CURRENT_LIST_DIR}/engine/engine_bench.cpp ${CMAKE_CURRENT_LIST_DIR}/engine/engine_virtual.cpp
    ${CMAKE_CURRENT_LIST_DIR}/engine/engine_record.cpp ${CMAKE_CURRENT_LIST_DIR}/recording/replay.cpp
    ${CMAKE_CURRENT_LIST_DIR}/devices/devices.cpp ${CMAKE_CURRENT_LIST_DIR}/engine/recovery.cpp ${CMAKE_CURRENT_LIST_DIR}/output/search_log.cpp
    ${CMAKE_CURRENT_LIST_DIR}/devices/mock_hardware.cpp ${CMAKE_CURRENT_LIST_DIR}/engine/engine_params.cpp
    ${CMAKE_CURRENT_LIST_DIR}/output/pictures.cpp ${CMAKE_CURRENT_LIST_DIR}/output/picture_log.cpp
    ${CMAKE_CURRENT_LIST_DIR}/engine/engine_live.cpp ${CMAKE_CURRENT_LIST_DIR}/output/live_encode.cpp
    ${CMAKE_CURRENT_LIST_DIR}/engine/verifier_faults.cpp)
  target_link_libraries(saccade_daemon PUBLIC saccade_search saccade_verify saccade_sim opencv_imgproc opencv_imgcodecs
    saccade_camera_fake saccade_cia402_sim saccade_camera_devices saccade_sim_devices)
  target_compile_definitions(saccade_daemon PRIVATE SACCADE_HAVE_SIM_ENGINE=1)
endif()

add_executable(saccaded ${CMAKE_CURRENT_LIST_DIR}/main.cpp)
target_link_libraries(saccaded PRIVATE saccade_daemon CLI11::CLI11)
# The configuration saccaded reads without --config: where `cmake --install` (and the Debian
# package, configured with prefix /usr and sysconfdir /etc) puts it. A build run from its tree
# falls back to config/sim.yaml of the source; packages turn that off (debian/rules).
set(SACCADE_DEFAULT_CONFIG "${CMAKE_INSTALL_FULL_SYSCONFDIR}/saccade/saccaded.yaml" CACHE STRING
  "configuration file saccaded reads without --config")
option(SACCADE_SOURCE_CONFIG_FALLBACK "without --config and without SACCADE_DEFAULT_CONFIG, read the source tree's config/sim.yaml" ON)
target_compile_definitions(saccaded PRIVATE SACCADE_DEFAULT_CONFIG="${SACCADE_DEFAULT_CONFIG}")
if(SACCADE_SOURCE_CONFIG_FALLBACK)
  target_compile_definitions(saccaded PRIVATE SACCADE_SOURCE_CONFIG="${PROJECT_SOURCE_DIR}/config/sim.yaml")
endif()
saccade_warnings(saccaded)

install(TARGETS saccaded RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})

# The built-in scenes and the images they show, under <datadir>/saccade: the scene files name
# their images as ../../tests/data/X (from config/scenes/ of the source); the installed copies
# name ../images/X, which the scene loader resolves against the scene file's folder.
set(_scene_images "")
file(GLOB _scenes ${PROJECT_SOURCE_DIR}/config/scenes/*.yaml)
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/scenes)
foreach(scene ${_scenes})
  get_filename_component(_name ${scene} NAME)
  file(READ ${scene} _text)
  string(REGEX MATCHALL "\\.\\./\\.\\./tests/data/[A-Za-z0-9_.-]+" _refs "${_text}")
  foreach(ref ${_refs})
    string(REPLACE "../../tests/data/" "" _img "${ref}")
    list(APPEND _scene_images ${PROJECT_SOURCE_DIR}/tests/data/${_img})
  endforeach()
  string(REPLACE "../../tests/data/" "../images/" _text "${_text}")
  file(WRITE ${CMAKE_BINARY_DIR}/share/scenes/${_name} "${_text}")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${scene})
endforeach()
list(APPEND _scene_images ${PROJECT_SOURCE_DIR}/tests/data/stuff.jpg)  # saccade-bench perf's image
list(REMOVE_DUPLICATES _scene_images)
install(DIRECTORY ${CMAKE_BINARY_DIR}/share/scenes DESTINATION ${CMAKE_INSTALL_DATADIR}/saccade)
install(FILES ${_scene_images} DESTINATION ${CMAKE_INSTALL_DATADIR}/saccade/images)
# Where each image comes from; the licences are quoted in debian/copyright.
install(FILES ${PROJECT_SOURCE_DIR}/tests/data/PROVENANCE.md DESTINATION ${CMAKE_INSTALL_DOCDIR}/images)

# Units, sysusers.d, tmpfiles.d and /etc/saccade/saccaded.yaml: their paths are worked out when
# `cmake --install` runs, from the prefix given then (cmake/install_layout.cmake), so that
# `cmake --install build --prefix /usr` writes units naming /usr/sbin/saccaded and a
# configuration in /etc/saccade whatever prefix the build was configured with.
set(SACCADE_SYSTEMD_UNITDIR "" CACHE STRING
  "where the units go (empty: /lib/systemd/system for prefix /usr or /, else <prefix>/lib/systemd/system)")
install(CODE "
  set(SACCADE_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")
  set(SACCADE_BINARY_DIR \"${CMAKE_BINARY_DIR}\")
  set(SACCADE_SBINDIR \"${CMAKE_INSTALL_SBINDIR}\")
  set(SACCADE_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
  set(SACCADE_SYSCONFDIR \"${CMAKE_INSTALL_SYSCONFDIR}\")
  set(SACCADE_DATADIR \"${CMAKE_INSTALL_DATADIR}\")
  set(SACCADE_DOCDIR \"${CMAKE_INSTALL_DOCDIR}\")
  set(SACCADE_SYSTEMD_UNITDIR \"${SACCADE_SYSTEMD_UNITDIR}\")
  include(\"${PROJECT_SOURCE_DIR}/cmake/install_layout.cmake\")
")

# Recordings (docs/recording.md): ROS 1 bags through Debian's librosbag-storage (lz4 chunks by
# libroslz4) with the generated message classes of libsensor-msgs-dev and libstd-msgs-dev. Their
# headers need C++17 (std::allocator<void>::rebind) and Debian's pluginlib headers live in
# subfolders, so bag_io.cpp is a library of its own, the only one that sees them.
find_path(SACCADE_ROSBAG_INCLUDE rosbag/bag.h REQUIRED)
find_path(SACCADE_SENSOR_MSGS_INCLUDE sensor_msgs/JointState.h REQUIRED)
foreach(_lib rosbag_storage roslz4 rostime roscpp_serialization cpp_common console_bridge boost_filesystem)
  find_library(SACCADE_LIB_${_lib} ${_lib} REQUIRED)
  list(APPEND _bag_libs ${SACCADE_LIB_${_lib}})
endforeach()
add_library(saccade_bag STATIC ${CMAKE_CURRENT_LIST_DIR}/recording/bag_io.cpp)
set_target_properties(saccade_bag PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_include_directories(saccade_bag PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_include_directories(saccade_bag SYSTEM PRIVATE ${SACCADE_ROSBAG_INCLUDE} ${SACCADE_SENSOR_MSGS_INCLUDE}
  /usr/include/pluginlib /usr/include/class_loader /usr/include/rcpputils /usr/include/rcutils
  /usr/include/ament_index_cpp)
target_link_libraries(saccade_bag PRIVATE ${_bag_libs})
saccade_warnings(saccade_bag)
target_link_libraries(saccade_daemon PUBLIC saccade_bag)
