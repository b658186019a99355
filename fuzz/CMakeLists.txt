# libFuzzer harnesses, one per input the program parses (fuzz/README.md).
# Configure a Clang build with -DIMULAB_FUZZ=ON; each harness is a ctest
# test labelled fuzz that runs for IMULAB_FUZZ_SECONDS from its seed corpus
# (fuzz/corpus/NAME, read only) into a working corpus in the build tree.
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)
set(IMULAB_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz test runs")
add_custom_target(fuzzers)

function(imulab_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(fuzz_${name} ${F_SOURCES})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers fuzz_${name})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  set(artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts/${name})
  file(MAKE_DIRECTORY ${work} ${artifacts})
  # -timeout: one input taking 10 s is a hang (issue 9: never hangs);
  # -rss_limit_mb: a parser must not need 2 GiB for a small input.
  add_test(NAME fuzz.${name}
           COMMAND fuzz_${name} -max_total_time=${IMULAB_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
                   -print_final_stats=1 -artifact_prefix=${artifacts}/ ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  math(EXPR limit "${IMULAB_FUZZ_SECONDS} + 60")
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${limit})
endfunction()

imulab_fuzzer(recording SOURCES fuzz_recording.cpp LIBS imulab_record imulab_calib imulab_sim ZLIB::ZLIB)
imulab_fuzzer(csv SOURCES fuzz_csv.cpp LIBS imulab_calib)
imulab_fuzzer(calibration SOURCES fuzz_calibration.cpp LIBS imulab_calib)
imulab_fuzzer(stick_config SOURCES fuzz_stick_config.cpp LIBS imulab_sim)
imulab_fuzzer(filter_params SOURCES fuzz_filter_params.cpp LIBS imulab_fusion)
imulab_fuzzer(broad_shapes SOURCES fuzz_broad_shapes.cpp LIBS imulab_eval HDF5::HDF5)
# payload.cpp alone for --publish's URL: the MQTT client (libmosquitto) is
# not needed to parse it.
imulab_fuzzer(cli_specs SOURCES fuzz_cli_specs.cpp ${PROJECT_SOURCE_DIR}/src/mqtt/payload.cpp
              LIBS imulab_eval imulab_calib imulab_sim imulab_adxl345 imulab_record imulab_fusion
                   nlohmann_json::nlohmann_json)
# What a subscriber decodes off the broker; payload.cpp alone, as above.
imulab_fuzzer(mqtt_payload SOURCES fuzz_mqtt_payload.cpp ${PROJECT_SOURCE_DIR}/src/mqtt/payload.cpp
              LIBS imulab_record imulab_processing imulab_fusion nlohmann_json::nlohmann_json)
# protocol.cpp alone: the server's other sources (Beast, the live loop) are
# not needed to parse a message.
imulab_fuzzer(serve_message SOURCES fuzz_serve_message.cpp ${PROJECT_SOURCE_DIR}/src/serve/protocol.cpp
              LIBS imulab_core imulab_processing nlohmann_json::nlohmann_json)
