# Tests mirror the source tree (tests/algo/common tests algo/common, tests/firmware_service/dds
# tests firmware_service/dds, ...). Each folder owns its CMakeLists. The tools under tests/
# (sim, eval, bench, soak, fuzz, security, regression, deploy) exist only to test: see README.md.
include(GoogleTest)
include(${CMAKE_CURRENT_SOURCE_DIR}/dds_domains.cmake)
add_test(NAME tests.dds_domains_from_the_registry
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_dds_domains.sh ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(tests.dds_domains_from_the_registry PROPERTIES LABELS unit TIMEOUT 30)

# Test data is rendered at test time by the project's own generator, never
# committed. Fixtures: seq_small (320x240, moderate preset, 24 frames).
set(CANOPY_TESTDATA ${CMAKE_BINARY_DIR}/testdata)
set(CANOPY_TEST_SEQ ${CANOPY_TESTDATA}/moderate-320)
set(CANOPY_LOOPBACK_URI file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml)
add_test(NAME fixture.render_seq_small
         COMMAND canopy-sim --preset moderate --seed 7 --frames 24 --width 320 --height 240
                 --output ${CANOPY_TEST_SEQ})
set_tests_properties(fixture.render_seq_small PROPERTIES FIXTURES_SETUP seq_small LABELS fixture)

add_subdirectory(sim)
add_subdirectory(eval)
add_subdirectory(algo)
add_subdirectory(drivers)
add_subdirectory(firmware_service)
add_subdirectory(bench)
add_subdirectory(regression)
add_subdirectory(deploy)
add_subdirectory(soak)
add_subdirectory(security)
add_subdirectory(fuzz)
