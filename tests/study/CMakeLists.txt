# imulab study (src/study): the thesis's tables as data, the rig plans, and
# whole quick studies on the emulator checked against its injected truth.
imulab_add_test(test_study_thesis SOURCES test_thesis.cpp test_plan.cpp LIBS imulab_study LABELS unit)
imulab_add_test(test_study SOURCES test_study.cpp LIBS imulab_study imulab_stats imulab_estimation LABELS unit)
target_include_directories(test_study PRIVATE ${PROJECT_SOURCE_DIR}/tests/stats)
imulab_add_test(test_study_cli SOURCES test_study_cli.cpp LIBS imulab_test_run nlohmann_json::nlohmann_json LABELS e2e)
add_dependencies(test_study_cli imulab)
