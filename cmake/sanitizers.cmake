# Sanitizer builds: SACCADE_SANITIZE=address,undefined or thread (see CMakePresets.json).
# The asan and tsan presets compile at -O1 with -g1 (line tables and function names: a report's
# stack names file:line, not locals). Against RelWithDebInfo's -O2 -g that halves the compile time
# of an OpenCV-heavy translation unit here (engine_threads.cpp: 30 s -> 16 s of CPU), the largest
# share of CI's time (issue 28).
if(SACCADE_SANITIZE)
  add_compile_options(-fsanitize=${SACCADE_SANITIZE} -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=${SACCADE_SANITIZE})
  if(SACCADE_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
endif()
