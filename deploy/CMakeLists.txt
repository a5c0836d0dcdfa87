# What an operator installs besides the binaries.
install(FILES config/canopyd.toml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/canopy)
install(FILES cyclonedds-loopback.xml DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/canopy)
