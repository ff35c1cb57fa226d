# saccade_can: CAN frame transports (SocketCAN and a socketpair bus for tests).
add_library(saccade_can STATIC fd_transport.cpp socketcan_transport.cpp socketpair_transport.cpp)
target_include_directories(saccade_can PUBLIC ${PROJECT_SOURCE_DIR}/drivers ${PROJECT_SOURCE_DIR}/core)
saccade_warnings(saccade_can)
