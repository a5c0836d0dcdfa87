# canopy_tool_cli: the one command-line parser of every Canopy tool (CLI11,
# Debian libcli11-dev) with the shared exit codes, --help and --version.
# The version is the top-level project(... VERSION ...), configured once into
# canopy/tools/version.h. Header-only.
find_package(CLI11 CONFIG REQUIRED)
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/canopy/tools/version.h @ONLY)
add_library(canopy_tool_cli INTERFACE)
target_include_directories(canopy_tool_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                     ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(canopy_tool_cli INTERFACE CLI11::CLI11)

# Every tool's --help, --version and an unknown option (test/check_tool_cli.cmake),
# one test per tool built in this tree. Deferred to the end of the top-level
# CMakeLists: most tools are defined after this folder (tests/...), and
# fuzz_seed_gen only in the fuzz tree.
set(CANOPY_CLI_TOOLS
    canopyd canopyd-daemon canopy-replay canopy-record canopy-view canopy-dds-bench
    canopy-calibrate canopy-sim canopy-contact-sheet canopy-eval canopy-stereo canopy-bench
    canopy-security-bench canopy-config-fuzz fuzz_seed_gen ros2-grid-probe canopy-report
    canopy-soak
    CACHE INTERNAL "tools on canopy_tool_cli")
function(canopy_add_tool_cli_tests)
  foreach(tool IN LISTS CANOPY_CLI_TOOLS)
    if(NOT TARGET ${tool})
      continue()
    endif()
    set(name ${tool})
    if(tool STREQUAL "canopyd-daemon")
      set(name canopyd)  # the launcher's name: it execs the daemon with the same argv
    endif()
    add_test(NAME tool_cli.${tool}
             COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:${tool}> -DNAME=${name}
                     -DVERSION=${PROJECT_VERSION}
                     -P ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/test/check_tool_cli.cmake)
    set_tests_properties(tool_cli.${tool} PROPERTIES LABELS "unit;tools" TIMEOUT 30)
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL canopy_add_tool_cli_tests)
