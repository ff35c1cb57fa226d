# saccade-ptu-sim: the Modbus PTU simulator. The server is a library so tests can run it in-process.
add_library(saccade_ptu_sim_server STATIC ptu_sim_server.cpp)
target_include_directories(saccade_ptu_sim_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(saccade_ptu_sim_server PUBLIC saccade_pantilt saccade_sim PkgConfig::MODBUS Threads::Threads PRIVATE util)
saccade_warnings(saccade_ptu_sim_server)

add_executable(saccade-ptu-sim main.cpp)
target_link_libraries(saccade-ptu-sim PRIVATE saccade_ptu_sim_server CLI11::CLI11)
saccade_warnings(saccade-ptu-sim)
install(TARGETS saccade-ptu-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
