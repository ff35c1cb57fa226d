# libsaccade_drivers: hardware (camera, pantilt, can, usb), the simulated world (sim) and the device
# interfaces with the head model and the fault decorators (hal).
add_library(saccade_drivers INTERFACE)
foreach(module sim camera can pantilt usb hal)
  saccade_wanted(${module} wanted)
  if(wanted AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
    target_link_libraries(saccade_drivers INTERFACE saccade_${module})
  endif()
endforeach()
