# imulab study (src/study): the thesis's tables as data, the rig plans, and
# whole quick studies on the emulator checked against its injected truth.
imulab_add_test(test_study_thesis SOURCES test_thesis.cpp test_plan.cpp LIBS imulab_study LABELS unit)
imulab_add_test(test_study SOURCES test_study.cpp LIBS imulab_study imulab_stats imulab_estimation LABELS unit)
target_include_directories(test_study PRIVATE ${PROJECT_SOURCE_DIR}/tests/stats)
imulab_add_test(test_study_cli SOURCES test_study_cli.cpp LIBS imulab_test_run nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_study_cli imulab)
imulab_add_test(test_study_guided SOURCES test_study_guided.cpp LIBS imulab_test_run nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_study_guided imulab)

# The report of `imulab study --quick` in headless Chromium: every figure
# drew (tests/report/check_report.mjs, S2's check).
if(IMULAB_NODE AND EXISTS ${PROJECT_SOURCE_DIR}/tests/report/check_report.mjs)
  set(study_quick_dir ${CMAKE_CURRENT_BINARY_DIR}/quick-report)
  add_test(NAME study.quick.render
    COMMAND sh -c "rm -rf \"$1\" && exec \"$0\" study --quick --out \"$1\"" $<TARGET_FILE:imulab> ${study_quick_dir})
  set_tests_properties(study.quick.render PROPERTIES FIXTURES_SETUP study_quick_report LABELS "e2e" TIMEOUT 300)
  add_test(NAME study.quick.browser
    COMMAND ${IMULAB_NODE} ${PROJECT_SOURCE_DIR}/tests/report/check_report.mjs ${study_quick_dir}/report.html
            ${study_quick_dir}/report.png)
  set_tests_properties(study.quick.browser PROPERTIES FIXTURES_REQUIRED study_quick_report LABELS "e2e;browser"
    TIMEOUT 180 ENVIRONMENT IMULAB_WEB_NODE_MODULES=${IMULAB_WEB_NODE_MODULES})
endif()
