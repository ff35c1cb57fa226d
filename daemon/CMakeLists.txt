# saccaded: main, threads and queues, control server, configuration, logging, sd_notify.
saccade_wanted(daemon wanted)
if(wanted AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/daemon.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/daemon.cmake)
endif()
