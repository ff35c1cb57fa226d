# Each cmd_<module>.cpp registers its own subcommands (see registry.h) and is built when the
# library saccade_<module> is (so a partial SACCADE_ONLY build still links).
file(GLOB all_bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
set(bench_sources)
foreach(src ${all_bench_sources})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^cmd_" "" module ${name})
  if(TARGET saccade_${module})
    list(APPEND bench_sources ${src})
  endif()
endforeach()
# search and experiment run saccaded's engine (daemon/engine/engine_virtual.cpp).
if(TARGET saccade_daemon AND TARGET saccade_search AND TARGET saccade_sim AND TARGET saccade_verify)
  list(APPEND bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/sim_runner.cpp)
else()
  list(REMOVE_ITEM bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/cmd_search.cpp)
endif()
# perf pipeline runs the daemon's pipeline (daemon/engine/engine_bench.cpp), so it needs saccade_daemon
# with the sim engine rather than a saccade_pipeline library.
list(REMOVE_ITEM bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/cmd_pipeline.cpp)
if(TARGET saccade_daemon AND TARGET saccade_search AND TARGET saccade_sim AND TARGET saccade_verify)
  list(APPEND bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/cmd_pipeline.cpp)
endif()
# sweep renders a plate in the simulated world for the verifier.
if(TARGET saccade_sim AND TARGET saccade_verify)
  list(APPEND bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/verify_sweep.cpp)
endif()
# rank puts the object map over the simulated world's ground truth.
if(TARGET saccade_sim AND TARGET saccade_attention AND TARGET saccade_saliency)
  list(APPEND bench_sources ${CMAKE_CURRENT_SOURCE_DIR}/rank.cpp)
endif()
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
if(TARGET saccade_daemon AND TARGET saccade_search AND TARGET saccade_sim AND TARGET saccade_verify)
  target_link_libraries(saccade-bench PRIVATE saccade_daemon)
endif()
install(TARGETS saccade-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET saccade_camera_fake)  # perf camera runs V4L2Camera over the fake V4L2 kernel
  target_link_libraries(saccade-bench PRIVATE saccade_camera_fake)
endif()
