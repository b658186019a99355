# The fault-injection soak (README.md): the library and its test; the long
# version is the same binary with IMULAB_SOAK_SECONDS set.
add_library(imulab_soak STATIC soak.cpp)
target_include_directories(imulab_soak PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(imulab_soak PUBLIC imulab_runtime imulab_sim imulab_record)
imulab_add_test(test_soak SOURCES test_soak.cpp LIBS imulab_soak LABELS e2e)
