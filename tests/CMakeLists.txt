include(GoogleTest)
find_package(GTest REQUIRED)

# saccade_add_test(NAME SOURCES... LIBS ... [COST SECONDS]): one gtest executable, registered with
# CTest. COST: about how long each of its tests takes (seconds, release build); CTest starts the
# costly tests first, and on a fresh machine (no Testing/Temporary/CTestCostData.txt yet) only
# this tells it that a few long tests should not be left to the end of the suite, one core idle.
function(saccade_add_test name)
  cmake_parse_arguments(T "" "COST" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    SACCADE_DATA_DIR="${SACCADE_DATA_DIR}" SACCADE_SOURCE_DIR="${SACCADE_SOURCE_DIR}"
    SACCADE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  saccade_warnings(${name})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  if(NOT T_COST)
    set(T_COST 0)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}" SKIP_RETURN_CODE 77 COST ${T_COST})
endfunction()

# Each module owns tests/unit/<module>/CMakeLists.txt (and integration/, fuzz/ likewise).
file(GLOB unit_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/unit/*)
foreach(dir ${unit_dirs})
  get_filename_component(module ${dir} NAME)
  saccade_wanted(${module} wanted)
  if(wanted AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
saccade_wanted(daemon wanted)
if(wanted AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
if(SACCADE_FUZZ)
  add_subdirectory(fuzz)
endif()

# Who may include whom (docs/architecture.md, "Layers"): core/ and drivers/ include nothing from
# daemon/, core/ no Linux header. A source check, no build needed.
add_test(NAME layering_core_and_drivers_include_nothing_from_daemon
  COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/check-layering ${PROJECT_SOURCE_DIR})

# Clang's thread-safety analysis over the units that lock a saccade::Mutex (core/common/mutex.h):
# a guarded member touched without its lock fails. Needs the build's compile_commands.json and
# clang++ (tools/setup installs it); skipped where clang++ is missing. Not repeated in the
# sanitizer builds (the same sources, the same answer).
if(NOT SACCADE_SANITIZE)
  add_test(NAME thread_safety_analysis
    COMMAND python3 ${PROJECT_SOURCE_DIR}/tools/check-thread-safety ${CMAKE_BINARY_DIR} --jobs 2)
  set_tests_properties(thread_safety_analysis PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 COST 150)
endif()
