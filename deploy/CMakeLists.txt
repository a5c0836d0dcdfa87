# What an operator installs besides the binaries.
install(FILES cyclonedds-loopback.xml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/canopy)

# systemd integration (docs/operations.md). Destinations are relative to
# CMAKE_INSTALL_PREFIX (default /usr/local). Packagers configure with
# -DCMAKE_INSTALL_PREFIX=/usr -DCMAKE_INSTALL_SYSCONFDIR=/etc, which gives the
# paths written in deploy/systemd/canopyd.service as they are.
# The installed unit names the binary and the config where this install puts them.
if(IS_ABSOLUTE "${CMAKE_INSTALL_SYSCONFDIR}")
  set(CANOPY_INSTALLED_CONFDIR "${CMAKE_INSTALL_SYSCONFDIR}/canopy")
else()
  set(CANOPY_INSTALLED_CONFDIR "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR}/canopy")
endif()
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/systemd/canopyd.service canopy_unit)
string(REPLACE "/usr/bin/canopyd" "${CMAKE_INSTALL_FULL_BINDIR}/canopyd" canopy_unit "${canopy_unit}")
string(REPLACE "/etc/canopy/" "${CANOPY_INSTALLED_CONFDIR}/" canopy_unit "${canopy_unit}")
string(REPLACE "/usr/share/doc/canopy/" "${CMAKE_INSTALL_FULL_DOCDIR}/" canopy_unit "${canopy_unit}")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/canopyd.service CONTENT "${canopy_unit}")
# The installed default config runs the camera (config/canopyd-vehicle.toml;
# config/canopyd.toml is the replay example for the demo and README), its
# calibration path rewritten like the unit's.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/config/canopyd-vehicle.toml canopy_config)
string(REPLACE "/etc/canopy/" "${CANOPY_INSTALLED_CONFDIR}/" canopy_config "${canopy_config}")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/canopyd.toml CONTENT "${canopy_config}")
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/canopyd.toml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/canopy)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/systemd/canopyd.service
             ${CMAKE_CURRENT_SOURCE_DIR}/config/canopyd-vehicle.toml)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/canopyd.service DESTINATION lib/systemd/system)
install(FILES systemd/canopy.sysusers DESTINATION lib/sysusers.d RENAME canopy.conf)
install(FILES systemd/canopy.tmpfiles DESTINATION lib/tmpfiles.d RENAME canopy.conf)
# OPTIONAL: checked at install time, so files added after configuring are installed.
install(FILES ${PROJECT_SOURCE_DIR}/docs/operations.md DESTINATION ${CMAKE_INSTALL_DOCDIR} OPTIONAL)
# The docs the installed docs refer to: a reference docs/X is DOCDIR/X, any
# other repository path P is DOCDIR/P (tests/deploy/install_check.sh follows them).
install(FILES ${PROJECT_SOURCE_DIR}/docs/config.md ${PROJECT_SOURCE_DIR}/docs/daemon.md
              ${PROJECT_SOURCE_DIR}/docs/deadline-report.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${PROJECT_SOURCE_DIR}/drivers/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR}/drivers)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/soak/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/soak)
install(FILES udev/99-canopy-bumblebee.rules DESTINATION lib/udev/rules.d OPTIONAL)
# DDS Security (docs/security.md): the credential script and a systemd drop-in
# template; credentials themselves are made per installation, never shipped.
install(PROGRAMS security/make-security.sh DESTINATION ${CMAKE_INSTALL_DATADIR}/canopy/security)
install(FILES security/canopyd-security.conf DESTINATION ${CMAKE_INSTALL_DATADIR}/canopy/security)
install(FILES ${PROJECT_SOURCE_DIR}/docs/security.md DESTINATION ${CMAKE_INSTALL_DOCDIR} OPTIONAL)
# Shared memory (docs/dds.md): Cyclone's iceoryx config for planner processes,
# RouDi's memory pools and the script that starts RouDi with them.
install(FILES cyclonedds-shm.xml roudi.toml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/canopy)
install(PROGRAMS canopy-roudi.sh DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME canopy-roudi)
install(FILES ${PROJECT_SOURCE_DIR}/docs/dds.md ${PROJECT_SOURCE_DIR}/docs/ros2.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR} OPTIONAL)
