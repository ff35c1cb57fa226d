saccade_add_test(test_can SOURCES test_transport.cpp LIBS saccade_can)
