# The systemd service that records the stick from boot (README.md here).
# Installed under PREFIX/lib/systemd/system and PREFIX/lib/sysusers.d, both
# on systemd's search paths for PREFIX = /usr or /usr/local.
include(GNUInstallDirs)
set(IMULAB_BIN_DIR ${CMAKE_INSTALL_FULL_BINDIR})
set(IMULAB_SHARE_DIR ${CMAKE_INSTALL_FULL_DATADIR}/imulab)
configure_file(imulab-record.service.in ${CMAKE_CURRENT_BINARY_DIR}/imulab-record.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/imulab-record.service DESTINATION lib/systemd/system COMPONENT imulab_service)
install(FILES imulab.sysusers DESTINATION lib/sysusers.d RENAME imulab.conf COMPONENT imulab_service)
install(FILES imulab-record.env README.md DESTINATION ${CMAKE_INSTALL_DATADIR}/imulab COMPONENT imulab_service)
