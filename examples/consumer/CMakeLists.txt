# A program outside the imulab tree that uses the installed library:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<imulab prefix>
cmake_minimum_required(VERSION 3.25)
project(imulab_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(imulab 0.1 REQUIRED)
add_executable(vqf_on_emulator main.cpp)
target_link_libraries(vqf_on_emulator PRIVATE imulab::imulab)
