cmake_minimum_required(VERSION 3.25)
project(saccade VERSION 0.1.0 DESCRIPTION "Active multi-focal vision search daemon" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SACCADE_WERROR "Treat warnings as errors (on in CI)" OFF)
option(SACCADE_BUILD_TESTS "Build the unit and integration tests" ON)
option(SACCADE_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; see tools/fuzz)" OFF)
set(SACCADE_SANITIZE "" CACHE STRING "Sanitizers: '', 'address,undefined' or 'thread'")
# For working on one part while others are mid-change: e.g. -DSACCADE_ONLY="saliency;attention"
# builds just those modules (core, drivers, daemon), their tests and their bench commands.
set(SACCADE_ONLY "" CACHE STRING "Build only these modules (empty: everything)")
function(saccade_wanted name out)
  if(NOT SACCADE_ONLY OR name IN_LIST SACCADE_ONLY)
    set(${out} TRUE PARENT_SCOPE)
  else()
    set(${out} FALSE PARENT_SCOPE)
  endif()
endfunction()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

include(cmake/warnings.cmake)
include(cmake/sanitizers.cmake)
include(GNUInstallDirs)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d flann)
find_package(OpenCV 4 QUIET COMPONENTS saliency)  # contrib, for the benchmark baselines only
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# Where the committed images live; tests and the bench find them here, never in ../shared.
set(SACCADE_DATA_DIR "${CMAKE_SOURCE_DIR}/tests/data")
set(SACCADE_SOURCE_DIR "${CMAKE_SOURCE_DIR}")

add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(daemon)
add_subdirectory(tools)
if(SACCADE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Manual pages, bash completion and the documentation (the Debian package installs these too).
install(FILES docs/man/saccaded.8 DESTINATION ${CMAKE_INSTALL_MANDIR}/man8)
install(FILES docs/man/saccaded.yaml.5 DESTINATION ${CMAKE_INSTALL_MANDIR}/man5)
install(FILES docs/man/saccadectl.1 docs/man/saccade-bench.1 docs/man/saccade-ptu-sim.1 docs/man/saccade-calib.1
  docs/man/saccade-foxglove.1
  DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES tools/completion/saccadectl.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
  RENAME saccadectl)
install(FILES tools/completion/saccade-foxglove.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
  RENAME saccade-foxglove)
# The Foxglove layout for a search (docs/live-view.md).
install(FILES tools/saccade-foxglove/saccade-layout.json DESTINATION ${CMAKE_INSTALL_DATADIR}/saccade)
install(FILES README.md docs/architecture.md docs/config.md docs/drivers-camera.md docs/drivers-ptu.md
  docs/calibration.md docs/model.md docs/packaging.md docs/protocol.md docs/recording.md docs/results.md
  docs/webcam.md docs/live-view.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/img DESTINATION ${CMAKE_INSTALL_DOCDIR})
