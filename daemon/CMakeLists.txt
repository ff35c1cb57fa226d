# saccaded: main, threads and queues, control server, configuration, logging, sd_notify.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  include(${CMAKE_CURRENT_SOURCE_DIR}/daemon.cmake)
endif()
