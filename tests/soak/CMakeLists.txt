# tests/soak: canopy-soak, the soak harness (docs/operations.md, "Soak runs").
find_package(nlohmann_json 3 REQUIRED)

# The fault plan, the checks and the STATUS= reader: no processes, unit-tested.
add_library(canopy_soak_model STATIC soak_faults.cpp soak_checks.cpp daemon_status.cpp)
target_include_directories(canopy_soak_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(canopy_soak_model PUBLIC canopy_common)

# canopy-soak's parts: the command line, the log, the supervisor (the
# unit, canopy-view, /proc), the planner-side recorder (and the platform
# probe), the fault schedule as it runs (and the daemon config it writes),
# the checks at the end; canopy_soak.cpp only wires them.
add_executable(canopy-soak canopy_soak.cpp soak_options.cpp soak_log.cpp soak_supervisor.cpp
                           soak_process.cpp soak_recorder.cpp platform_probe.cpp soak_config.cpp
                           soak_schedule.cpp soak_verdict.cpp)
target_link_libraries(canopy-soak PRIVATE canopy_soak_model canopy_dds canopy_service canopy_tool_cli
                                          nlohmann_json::nlohmann_json
                                          Threads::Threads)
target_compile_definitions(canopy-soak PRIVATE
    CANOPY_SOAK_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    CANOPY_SOAK_CYCLONEDDS_URI="${CANOPY_LOOPBACK_URI}")
# It runs these from its own bin folder.
add_dependencies(canopy-soak canopyd canopy-view canopy-sim canopy-report)

add_executable(test_soak_checks test_soak_checks.cpp)
target_link_libraries(test_soak_checks PRIVATE canopy_soak_model GTest::gtest_main)
gtest_discover_tests(test_soak_checks PROPERTIES LABELS "soak;unit")
add_executable(test_daemon_status test_daemon_status.cpp)
target_link_libraries(test_daemon_status PRIVATE canopy_soak_model GTest::gtest_main)
gtest_discover_tests(test_daemon_status PROPERTIES LABELS "soak;unit")

# The short soak: every fault kind once, compressed, about 2.5 minutes of
# wall time (canopyd, canopy-view, canopy-sim and canopy-report must be built).
add_test(NAME soak.short
         COMMAND canopy-soak --duration-s 150 --output ${CMAKE_CURRENT_BINARY_DIR}/soak-short
                 --start-limit-burst 10 --tolerance-pct 5)
set_tests_properties(soak.short PROPERTIES LABELS soak TIMEOUT 420
                     ENVIRONMENT "CYCLONEDDS_URI=${CANOPY_LOOPBACK_URI}" RUN_SERIAL TRUE)

# canopy-report on a soak log: the summary lists the fault with its recovery
# time and the RSS/fd start and end; a malformed line is named.
add_test(NAME soak.report_reads_soak_log
         COMMAND canopy-report ${CMAKE_CURRENT_SOURCE_DIR}/testdata/mini-soak-log.jsonl
                 --output ${CMAKE_CURRENT_BINARY_DIR}/mini-soak-report)
set_tests_properties(soak.report_reads_soak_log PROPERTIES LABELS "soak;unit"
  PASS_REGULAR_EXPRESSION "RSS start 58\\.6 MB, end 59\\.6 MB.*unplug +2\\.0 +PASS +0\\.60")
# The daemon counters come from the structured status records (the last
# one of each process), not from the STATUS= text.
add_test(NAME soak.report_reads_status_records
         COMMAND canopy-report ${CMAKE_CURRENT_SOURCE_DIR}/testdata/mini-soak-log.jsonl)
set_tests_properties(soak.report_reads_status_records PROPERTIES LABELS "soak;unit"
  PASS_REGULAR_EXPRESSION "daemon counters \\(last STATUS= of each of 1 processes\\): misses 3, drops 4")
add_test(NAME soak.report_names_malformed_line
         COMMAND canopy-report ${CMAKE_CURRENT_SOURCE_DIR}/testdata/malformed-soak-log.jsonl)
set_tests_properties(soak.report_names_malformed_line PROPERTIES LABELS "soak;unit"
  PASS_REGULAR_EXPRESSION "malformed-soak-log\\.jsonl:2: not a JSON object")
# The command line (CLI11, canopy/tools/cli.h; --help, --version and an
# unknown option: tool_cli.canopy-soak): the help lists the fault kinds, a
# bad value is refused naming the flag.
add_test(NAME soak.cli_help COMMAND canopy-soak --help)
set_tests_properties(soak.cli_help PROPERTIES LABELS "soak;unit"
  PASS_REGULAR_EXPRESSION "usage: canopy-soak \\[--duration-s N\\].*Fault kinds: bus-reset")
add_test(NAME soak.cli_rejects_bad_value COMMAND canopy-soak --fps 0)
set_tests_properties(soak.cli_rejects_bad_value PROPERTIES LABELS "soak;unit"
  PASS_REGULAR_EXPRESSION "--fps: bad value '0'")
add_test(NAME soak.cli_rejects_unknown_fault COMMAND canopy-soak --faults explode@3)
set_tests_properties(soak.cli_rejects_unknown_fault PROPERTIES LABELS "soak;unit"
  PASS_REGULAR_EXPRESSION "--faults: fault 'explode@3': unknown kind 'explode'")

# Installed beside canopyd for soaks on the vehicle (docs/operations.md, "Soak runs").
install(TARGETS canopy-soak RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
