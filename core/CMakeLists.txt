# libsaccade_core: algorithms only (no threads, devices or Linux headers).
# Each module is its own static library so that one module can be built and tested alone;
# saccade_core bundles whichever modules exist.
add_library(saccade_core INTERFACE)
foreach(module saliency attention verify geometry search calib)
  saccade_wanted(${module} wanted)
  if(wanted AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
    target_link_libraries(saccade_core INTERFACE saccade_${module})
  endif()
endforeach()
