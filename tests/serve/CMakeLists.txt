# imulab serve (issue 7): the server in C++ (assets only, 404s, 20 clients,
# a client that never reads), the live stream on the emulated stick and the
# replay player; the page end to end in headless Chromium (*.mjs).
imulab_add_test(test_serve SOURCES test_server.cpp test_stream.cpp
                LIBS imulab_serve imulab_web_assets imulab_sim imulab_probe imulab_stick nlohmann_json::nlohmann_json
                LABELS unit)
target_include_directories(test_serve PRIVATE ${PROJECT_SOURCE_DIR})

foreach(t serve_page serve_replay serve_calibrated serve_latency)
  add_test(NAME serve.e2e.${t}
           COMMAND ${IMULAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/${t}.mjs $<TARGET_FILE:imulab> ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(serve.e2e.${t} PROPERTIES LABELS "e2e;browser" TIMEOUT 120
                       ENVIRONMENT "IMULAB_WEB_NODE_MODULES=${IMULAB_WEB_NODE_MODULES}")
endforeach()

# The page's latency recorder on injected times, in node (web/src/serve/latency.ts).
add_test(NAME serve.latency_recorder COMMAND ${IMULAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/latency_recorder.mjs)
set_tests_properties(serve.latency_recorder PROPERTIES LABELS unit ENVIRONMENT "IMULAB_WEB_NODE_MODULES=${IMULAB_WEB_NODE_MODULES}")
# The 3D views' render governor on injected costs, in node (web/src/serve/render_governor.ts).
add_test(NAME serve.render_governor COMMAND ${IMULAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/render_governor.mjs)
set_tests_properties(serve.render_governor PROPERTIES LABELS unit ENVIRONMENT "IMULAB_WEB_NODE_MODULES=${IMULAB_WEB_NODE_MODULES}")
