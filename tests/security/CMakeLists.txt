# DDS Security (docs/security.md): multi-process tests on loopback with
# credentials made at test time by deploy/security/make-security.sh.
# Label `security` (the latency benchmark also `bench`). Domain ids: the
# SECURITY_* entries of tests/dds_domains.cmake.
set(CANOPY_MAKE_SECURITY ${PROJECT_SOURCE_DIR}/deploy/security/make-security.sh)
set(CANOPY_SEC_CREDENTIALS ${CMAKE_CURRENT_BINARY_DIR}/credentials)
# A second, unrelated installation: its identities come from another CA.
set(CANOPY_SEC_FOREIGN ${CMAKE_CURRENT_BINARY_DIR}/foreign-credentials)
set(CANOPY_SEC_LOOPBACK ${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml)

# Fixture: both sets of credentials, governing SECURITY_FIRST..SECURITY_LAST
# (SECURITY_OUTSIDE_RANGE stays outside).
set(canopy_sec_domains ${CANOPY_DOMAIN_SECURITY_FIRST}-${CANOPY_DOMAIN_SECURITY_LAST})
add_test(NAME fixture.security_credentials
  COMMAND sh -c "\"$0\" --out \"$1\" --domains $3 >/dev/null && \"$0\" --out \"$2\" --domains $3 >/dev/null"
          ${CANOPY_MAKE_SECURITY} ${CANOPY_SEC_CREDENTIALS} ${CANOPY_SEC_FOREIGN} ${canopy_sec_domains})
# It also requires seq_small (the replay canopyd runs on), so the tests need
# name one fixture only: gtest_discover_tests splits a list-valued property.
set_tests_properties(fixture.security_credentials PROPERTIES
  FIXTURES_SETUP security_credentials FIXTURES_REQUIRED seq_small LABELS fixture TIMEOUT 120)

# The script itself: layout, signatures, permissions, idempotence, errors.
add_test(NAME security.make_security_script
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_make_security.sh ${CANOPY_MAKE_SECURITY})
set_tests_properties(security.make_security_script PROPERTIES LABELS security TIMEOUT 240)

add_executable(test_security test_security.cpp)
target_link_libraries(test_security PRIVATE canopy_test_dds_domains canopy_dds GTest::gtest)
target_compile_definitions(test_security PRIVATE
  CANOPYD_PATH="$<TARGET_FILE:canopyd>"
  CANOPY_TEST_SEQ="${CANOPY_TEST_SEQ}"
  CANOPY_LOOPBACK_XML="${CANOPY_SEC_LOOPBACK}"
  CANOPY_CREDENTIALS="${CANOPY_SEC_CREDENTIALS}"
  CANOPY_FOREIGN_CREDENTIALS="${CANOPY_SEC_FOREIGN}")
add_dependencies(test_security canopyd)
gtest_discover_tests(test_security
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS security FIXTURES_REQUIRED security_credentials
             TIMEOUT 90 RESOURCE_LOCK cpu_heavy)

# The latency cost of security: canopy-security-bench runs a publisher
# process (canopyd identity) and a planner process (planner identity) over
# the plain loopback configuration, then with their <Security> sections, and
# prints TerrainMap/Health/ROS grid p50/p99/max and publishMap times. A
# measurement, not a timed test: it fails only if maps do not arrive. For a
# real number run it by hand with --samples 600 on an idle machine.
add_executable(canopy-security-bench canopy_security_bench.cpp)
target_link_libraries(canopy-security-bench PRIVATE canopy_test_dds_domains canopy_dds canopy_tool_cli)
add_test(NAME security.latency_bench
  COMMAND canopy-security-bench --loopback ${CANOPY_SEC_LOOPBACK}
          --credentials ${CANOPY_SEC_CREDENTIALS} --samples 45 --domain ${CANOPY_DOMAIN_SECURITY_BENCH})
set_tests_properties(security.latency_bench PROPERTIES
  LABELS "security;bench" FIXTURES_REQUIRED security_credentials TIMEOUT 120
  RUN_SERIAL TRUE)  # a latency measurement: nothing else may load the machine meanwhile
