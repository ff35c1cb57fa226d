# libFuzzer targets for every parser of outside input (tools/fuzz builds them in build-fuzz and
# runs them). Clang only: configure with -DSACCADE_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++
# -DSACCADE_SANITIZE=address,undefined -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link, so that the
# module libraries carry the same instrumentation as the targets.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SACCADE_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++, see tools/fuzz")
endif()

set(FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
add_custom_target(saccade_fuzzers)

# saccade_add_fuzzer(NAME LIBS ...): NAME.cpp as a libFuzzer executable, and NAME_replay, a gtest
# that runs every committed input (corpus/NAME/*, regressions/NAME/*) through the same function
# once, registered with CTest.
function(saccade_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  foreach(lib ${F_LIBS})
    if(lib MATCHES "^saccade_" AND NOT TARGET ${lib})
      message(STATUS "fuzz: ${name} skipped, ${lib} is not in this build")
      return()
    endif()
  endforeach()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_compile_definitions(${name} PRIVATE SACCADE_FUZZ_DATA_DIR="${FUZZ_DIR}/data")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  saccade_warnings(${name})
  add_dependencies(saccade_fuzzers ${name})

  add_executable(${name}_replay ${name}.cpp replay_main.cpp)
  target_link_libraries(${name}_replay PRIVATE ${F_LIBS} GTest::gtest)
  target_compile_definitions(${name}_replay PRIVATE SACCADE_FUZZ_DATA_DIR="${FUZZ_DIR}/data"
    SACCADE_FUZZ_CORPUS="${FUZZ_DIR}/corpus/${name}" SACCADE_FUZZ_REGRESSIONS="${FUZZ_DIR}/regressions/${name}")
  saccade_warnings(${name}_replay)
  add_dependencies(saccade_fuzzers ${name}_replay)
  add_test(NAME ${name}_replay COMMAND ${name}_replay)
  set_tests_properties(${name}_replay PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

saccade_add_fuzzer(fuzz_protocol LIBS saccade_daemon)
saccade_add_fuzzer(fuzz_config LIBS saccade_daemon saccade_camera saccade_pantilt yaml-cpp)
saccade_add_fuzzer(fuzz_scene LIBS saccade_sim)
saccade_add_fuzzer(fuzz_canopen LIBS saccade_pantilt saccade_can)
saccade_add_fuzzer(fuzz_modbus LIBS saccade_pantilt Threads::Threads)
saccade_add_fuzzer(fuzz_v4l2 LIBS saccade_camera_fake saccade_camera)
saccade_add_fuzzer(fuzz_mjpeg LIBS saccade_camera)
saccade_add_fuzzer(fuzz_ptu_sim LIBS saccade_ptu_sim_server)
saccade_add_fuzzer(fuzz_sample_image LIBS saccade_verify opencv_core)
