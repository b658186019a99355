find_package(benchmark REQUIRED)
add_executable(bench_emulated_stick bench_emulated_stick.cpp)
target_link_libraries(bench_emulated_stick PRIVATE imulab_sim imulab_stick imulab_runtime imulab_processing benchmark::benchmark)

# The loop's wake-up lateness against cyclictest's (rt-tests), one run.
add_executable(bench_loop_latency bench_loop_latency.cpp)
target_link_libraries(bench_loop_latency PRIVATE imulab_runtime imulab_sim imulab_stick CLI11::CLI11
                      nlohmann_json::nlohmann_json)

# The Allan deviation of 10⁷ samples × 3 axes: cumulative sums against the direct sum.
add_executable(bench_allan bench_allan.cpp)
target_link_libraries(bench_allan PRIVATE imulab_stats)

# Every registered orientation filter's update, 9D and 6D, against one
# quaternion multiply-normalise; and N updates of one filter for callgrind.
add_executable(bench_fusion bench_fusion.cpp)
target_link_libraries(bench_fusion PRIVATE imulab_fusion benchmark::benchmark)
add_executable(bench_fusion_instructions bench_fusion_instructions.cpp)
target_link_libraries(bench_fusion_instructions PRIVATE imulab_fusion)

# imulab serve: sample-to-client latency over WebSocket on the emulated stick
# in real time, against the loopback WebSocket round trip (src/serve).
add_executable(bench_serve_latency bench_serve_latency.cpp)
target_link_libraries(bench_serve_latency PRIVATE imulab_serve imulab_sim imulab_probe imulab_stick nlohmann_json::nlohmann_json)
target_include_directories(bench_serve_latency PRIVATE ${PROJECT_SOURCE_DIR})
# ... and to the browser: the page in headless Chromium with a C++ client as the
# baseline, the same run (`ninja bench_serve_browser`: 20 s; run the script
# itself for --seconds).
add_custom_target(bench_serve_browser
  COMMAND ${CMAKE_COMMAND} -E env IMULAB_WEB_NODE_MODULES=${IMULAB_WEB_NODE_MODULES}
          ${IMULAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/bench_serve_browser.mjs $<TARGET_FILE:imulab> $<TARGET_FILE:bench_serve_latency>
  DEPENDS imulab bench_serve_latency
  USES_TERMINAL VERBATIM)

# imulab study: the default and quick studies and a --from re-analysis,
# against one experiment, in the same run (src/study).
add_executable(bench_study bench_study.cpp)
target_link_libraries(bench_study PRIVATE imulab_study benchmark::benchmark)
target_include_directories(bench_study PRIVATE ${PROJECT_SOURCE_DIR})
