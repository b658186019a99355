# The report renderer (src/report, web/src/report): JSON, CSV and HTML by
# unit tests; the sample report drawn in headless Chromium (every figure
# drew, no console error, no network), and a broken figure reported as such.
add_library(imulab_report_sample STATIC sample_document.cpp)
target_link_libraries(imulab_report_sample PUBLIC imulab_report PRIVATE imulab_stats)
target_include_directories(imulab_report_sample PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

imulab_add_test(test_report SOURCES test_report.cpp LIBS imulab_report_sample imulab_web_assets
  nlohmann_json::nlohmann_json LABELS unit)

add_executable(render_sample_report render_sample_report.cpp)
target_link_libraries(render_sample_report PRIVATE imulab_report_sample nlohmann_json::nlohmann_json)

set(sample_dir ${CMAKE_CURRENT_BINARY_DIR}/sample)
add_test(NAME report.sample.render COMMAND render_sample_report ${sample_dir})
add_test(NAME report.sample.broken.render COMMAND render_sample_report ${sample_dir}-broken --broken)
set_tests_properties(report.sample.render PROPERTIES FIXTURES_SETUP report_sample LABELS "e2e")
set_tests_properties(report.sample.broken.render PROPERTIES FIXTURES_SETUP report_sample_broken LABELS "e2e")

add_test(NAME report.browser
  COMMAND ${IMULAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/check_report.mjs ${sample_dir}/report.html ${sample_dir}/report.png)
set_tests_properties(report.browser PROPERTIES FIXTURES_REQUIRED report_sample LABELS "e2e;browser" TIMEOUT 120
  ENVIRONMENT IMULAB_WEB_NODE_MODULES=${IMULAB_WEB_NODE_MODULES})
# The check must be able to fail: the broken sample has to fail, naming the
# broken figure (and only that figure: the others still draw).
add_test(NAME report.browser.detects_broken_figure
  COMMAND ${IMULAB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/check_report.mjs ${sample_dir}-broken/report.html
          ${sample_dir}-broken/report.png)
set_tests_properties(report.browser.detects_broken_figure PROPERTIES FIXTURES_REQUIRED report_sample_broken
  LABELS "e2e;browser" TIMEOUT 120 ENVIRONMENT IMULAB_WEB_NODE_MODULES=${IMULAB_WEB_NODE_MODULES}
  PASS_REGULAR_EXPRESSION "^FAIL figure broken-log-axis: [^\n]*logarithmic axis\n$"
  )
# And the network check must be able to fail: the sample with its
# Content-Security-Policy removed and an image from a (closed) local port
# added by hand — something render_html itself cannot produce.
add_test(NAME report.browser.detects_network_request
  COMMAND sh -c "sed -e 's|<meta http-equiv=\"Content-Security-Policy\"[^>]*>||' -e 's|<main>|<main><img src=\"http://127.0.0.1:9/external.png\">|' \"$0\" > \"$1\" && exec \"$2\" \"$3\" \"$1\" \"$1.png\""
          ${sample_dir}/report.html ${sample_dir}/report-with-request.html ${IMULAB_NODE}
          ${CMAKE_CURRENT_SOURCE_DIR}/check_report.mjs)
set_tests_properties(report.browser.detects_network_request PROPERTIES FIXTURES_REQUIRED report_sample
  LABELS "e2e;browser" TIMEOUT 120 ENVIRONMENT IMULAB_WEB_NODE_MODULES=${IMULAB_WEB_NODE_MODULES}
  PASS_REGULAR_EXPRESSION "FAIL network request: http://127.0.0.1:9/external.png")
