# tests/fuzz/semantic: canopy-config-fuzz, the semantic fuzzer (issue 19).
# Generated configs and sequence files through `canopyd --check-config` and
# a short replay run: no crash, exit 0 whenever the check accepted, exit 1
# from the daemon whenever it refused. Built in every tree (g++ and the
# clang fuzz tree), needs no libFuzzer; README.md beside tests/fuzz.
add_executable(canopy-config-fuzz canopy_config_fuzz.cpp case_generator.cpp child_run.cpp)
target_compile_definitions(canopy-config-fuzz PRIVATE
  CANOPY_FUZZ_CANOPYD="$<TARGET_FILE:canopyd>"
  CANOPY_FUZZ_SEQUENCE="${CANOPY_TEST_SEQ}"
  CANOPY_FUZZ_CYCLONEDDS_URI="${CANOPY_LOOPBACK_URI}")
target_link_libraries(canopy-config-fuzz PRIVATE canopy_tool_cli canopy_test_dds_domains)
add_dependencies(canopy-config-fuzz canopyd)

# A short run with a seed drawn at run time (printed; a failure names the
# seed and the case, the files stay in the output folder).
add_test(NAME fuzz_semantic.short
         COMMAND canopy-config-fuzz --cases 40 --max-seconds 60
                 --out ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(fuzz_semantic.short PROPERTIES
  LABELS "fuzz_semantic;service" FIXTURES_REQUIRED seq_small TIMEOUT 150
  RESOURCE_LOCK cpu_heavy)
