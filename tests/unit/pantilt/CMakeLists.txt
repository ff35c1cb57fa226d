saccade_add_test(test_pantilt
  SOURCES test_canopen.cpp test_canopen_master.cpp
  LIBS saccade_pantilt saccade_cia402_sim)
