# The core helpers: comma-separated numbers of the command line's specs.
imulab_add_test(test_core SOURCES test_number_list.cpp LIBS imulab_core LABELS unit)
