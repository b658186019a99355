# imulab_add_test(NAME SOURCES ... LIBS ... LABELS ...)
# Labels: unit (fast, always), conformance (driver x emulator sweeps),
# e2e (whole programs), data (reads ../shared/data, skips without it).
function(imulab_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  # A sanitized build's peak memory is mostly the sanitizer's (shadow memory,
  # AddressSanitizer's quarantine of freed blocks): the memory-bound tests
  # still run the program there, but assert their bounds only when this is 1.
  if(IMULAB_SANITIZE_LABEL)
    set(memory_measurable 0)
  else()
    set(memory_measurable 1)
  endif()
  target_compile_definitions(${name} PRIVATE
    IMULAB_SHARED_DATA_DIR="${IMULAB_SHARED_DATA_DIR}"
    IMULAB_BINARY_DIR="${PROJECT_BINARY_DIR}"
    IMULAB_MEMORY_IS_MEASURABLE=${memory_measurable})
  if(IMULAB_SANITIZE_LABEL)
    list(APPEND T_LABELS ${IMULAB_SANITIZE_LABEL})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
  # The labels are set by a script ctest runs after the discovered list: a
  # list given to gtest_discover_tests' PROPERTIES is split on the way
  # ("unit;data" became LABELS unit and a stray property named data, so
  # `ctest -L data` found nothing).
  set(labels_script "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  file(WRITE "${labels_script}"
       "foreach(t IN LISTS ${name}_TESTS)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${T_LABELS}\")\nendforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_script}")
endfunction()

imulab_add_test(test_bus SOURCES bus/test_bus.cpp LIBS imulab_emulator LABELS unit)

# A sanitized build (cmake/Sanitizers.cmake) labels every test: the
# directory's LABELS reach the tests of add_test, imulab_add_test adds it to
# the discovered ones, so `ctest -L asan` is the whole suite.
if(IMULAB_SANITIZE_LABEL)
  set_property(DIRECTORY PROPERTY LABELS ${IMULAB_SANITIZE_LABEL})
endif()

set(test_dirs core sim probe devices/adxl345 devices/hmc5883l devices/qmc5883l devices/itg3200 preload app
              estimation calib fusion runtime record replay processing stats eval web report study serve
              fuzz iio mqtt packaging soak)
# ThreadSanitizer checks only code that runs on more than one thread: the
# acquisition loop and its executor, the recording's writer thread (runtime,
# record), the WebSocket server and its streams (serve), the MQTT client's
# network thread (mqtt), the preload library called from several threads
# of one program (preload), eval's per-trial workers (eval), and whole programs
# that start them (app, soak). The rest of the suite is single-threaded, and
# the asan build runs it; leaving it out keeps a tsan build to about half.
if(IMULAB_SANITIZE_LABEL STREQUAL "tsan")
  set(test_dirs app preload runtime record eval serve mqtt soak)
endif()
foreach(dir ${test_dirs})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

