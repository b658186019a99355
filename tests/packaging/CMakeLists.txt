# packaging/systemd: the unit verified by systemd-analyze, its defaults equal
# to the options file's, and its ExecStart accepted by imulab record.
include(GNUInstallDirs)
imulab_add_test(test_systemd_unit SOURCES test_systemd_unit.cpp
  LIBS imulab_test_run imulab_record LABELS e2e)
target_compile_definitions(test_systemd_unit PRIVATE
  IMULAB_UNIT_FILE="${PROJECT_BINARY_DIR}/packaging/systemd/imulab-record.service"
  IMULAB_ENV_FILE="${PROJECT_SOURCE_DIR}/packaging/systemd/imulab-record.env"
  IMULAB_SYSUSERS_FILE="${PROJECT_SOURCE_DIR}/packaging/systemd/imulab.sysusers"
  IMULAB_INSTALLED_BIN="${CMAKE_INSTALL_FULL_BINDIR}/imulab")
add_dependencies(test_systemd_unit imulab)
