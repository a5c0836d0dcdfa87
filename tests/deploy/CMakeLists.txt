# Deployment: the systemd unit (verify, exposure), the install tree, canopy-report.
# Shell scripts; each prints what it checked and FAIL: with the reason.
find_program(CANOPY_SYSTEMD_ANALYZE systemd-analyze REQUIRED)  # package systemd (install-deps.sh)
set(canopy_unit ${PROJECT_SOURCE_DIR}/deploy/systemd/canopyd.service)
set(here ${CMAKE_CURRENT_SOURCE_DIR})

add_test(NAME deploy.unit_verify
         COMMAND ${here}/unit_verify.sh ${canopy_unit} $<TARGET_FILE:canopyd>)
add_test(NAME deploy.unit_security COMMAND ${here}/unit_security.sh ${canopy_unit} 2.5)

# The absolute paths this build installs to (deploy/CMakeLists.txt computes the config dir).
if(IS_ABSOLUTE "${CMAKE_INSTALL_SYSCONFDIR}")
  set(canopy_confdir "${CMAKE_INSTALL_SYSCONFDIR}/canopy")
else()
  set(canopy_confdir "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR}/canopy")
endif()
add_test(NAME deploy.install
         COMMAND ${here}/install_check.sh ${CMAKE_BINARY_DIR} ${CMAKE_INSTALL_PREFIX}
                 ${canopy_confdir} ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DOCDIR})

add_test(NAME deploy.report COMMAND ${here}/report_check.sh $<TARGET_FILE:canopy-report>)

# canopyd's real system calls and socket families against the unit's filters.
add_test(NAME deploy.unit_syscalls
         COMMAND ${here}/syscalls_check.sh ${canopy_unit} $<TARGET_FILE:canopyd> ${CANOPY_TEST_SEQ}
                 ${CANOPY_LOOPBACK_URI} ${CANOPY_DOMAIN_SYSCALLS_CHECK})
set_tests_properties(deploy.unit_syscalls PROPERTIES FIXTURES_REQUIRED seq_small SKIP_RETURN_CODE 77)

set_tests_properties(deploy.unit_verify deploy.unit_security deploy.install deploy.report
                     deploy.unit_syscalls PROPERTIES LABELS deploy TIMEOUT 60)
