cmake_minimum_required(VERSION 3.25)
project(imulab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the LD_PRELOAD library links the emulator
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers)

option(IMULAB_BUILD_TESTS "Build the test suite" ON)
option(IMULAB_BUILD_BENCH "Build the benchmarks" ON)
option(IMULAB_FUZZ "Build the libFuzzer harnesses of fuzz/ (Clang only)" OFF)
include(${PROJECT_SOURCE_DIR}/cmake/Sanitizers.cmake)  # -DIMULAB_SANITIZE=address,undefined | thread

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# Data shipped beside the project (never inside it); tests that read it skip
# cleanly when it is absent.
set(IMULAB_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Optional real recordings")

add_subdirectory(src/core)
add_subdirectory(src/bus)
add_subdirectory(src/emulator)
add_subdirectory(src/sim)
add_subdirectory(src/devices)
add_subdirectory(src/preload)
# Later layers: each folder one CMake target (added as they land).
foreach(layer estimation calib fusion runtime record mqtt replay processing stats eval report study serve iio)
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/${layer}/CMakeLists.txt)
    add_subdirectory(src/${layer})
  endif()
endforeach()
add_subdirectory(web)  # the browser front ends, embedded (imulab_web_assets)
add_subdirectory(apps/imulab)
add_subdirectory(packaging/systemd)  # imulab-record.service for a Raspberry Pi
# The installable C++ library: headers, static libraries, the CMake package
# imulab::imulab and imulab.pc (cmake/ImulabInstall.cmake), after every library.
include(${PROJECT_SOURCE_DIR}/cmake/ImulabInstall.cmake)
# The Python module imulab (python/README.md), on by default with pybind11.
# Debian's Python, where python3-pybind11 and python3-numpy live (a pyenv
# or venv python3 earlier on PATH has neither); -DPython_EXECUTABLE=… wins.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the imulab module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
option(IMULAB_PYTHON "Build the Python module imulab (python/, pybind11)" ${pybind11_FOUND})
if(IMULAB_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(IMULAB_FUZZ)
  enable_testing()  # the harnesses run as ctest tests labelled fuzz
  add_subdirectory(fuzz)
endif()

if(IMULAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
  add_subdirectory(examples)  # the installed library consumed by another project
endif()

# After enable_testing(): python/ registers its pytest run.
if(IMULAB_PYTHON AND EXISTS ${PROJECT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
