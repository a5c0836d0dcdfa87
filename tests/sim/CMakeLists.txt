# canopy-sim: polarized-stereo scene renderer with exact ground truth (issue 3).
find_package(nlohmann_json 3 REQUIRED)
add_library(canopy_sim
  src/presets.cpp
  src/world.cpp
  src/renderer.cpp
  src/sim_sequence.cpp
)
target_include_directories(canopy_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(canopy_sim PUBLIC canopy_sequence canopy_bumblebee_raw opencv_core
                                        opencv_imgcodecs Threads::Threads
                                 PRIVATE nlohmann_json::nlohmann_json)
add_executable(canopy-sim tools/canopy_sim_main.cpp)
target_link_libraries(canopy-sim PRIVATE canopy_sim canopy_tool_progress canopy_tool_cli)
# Installed: canopy-soak runs it, and it renders replay or sim-camera sequences on the vehicle.
install(TARGETS canopy-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# sim_test_support.h (scene helpers shared by the sim tests and tests/algo's
# test_trunks), for tests only.
add_library(canopy_sim_test_support INTERFACE)
target_include_directories(canopy_sim_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(canopy_sim_test_support INTERFACE canopy_sim)

# Tests (label: sim). Small images (160x120) keep the whole set to a few seconds.
foreach(name test_sim_geometry test_sim_determinism test_sim_polarization)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE canopy_sim GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS sim DISCOVERY_TIMEOUT 30)
endforeach()
# Written scene.json / poses.txt read back as canopy-eval reads them; --preset random.
foreach(name test_sim_scene_truth test_sim_random)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE canopy_sim nlohmann_json::nlohmann_json GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS sim DISCOVERY_TIMEOUT 30)
endforeach()

# The CLI itself: a tiny sequence with raw frames, and a bad argument that must fail.
add_test(NAME sim_cli_writes_sequence
         COMMAND canopy-sim --preset standing-water --seed 3 --frames 2 --width 64 --height 48
                 --raw --frame-info --output ${CMAKE_CURRENT_BINARY_DIR}/cli_sequence)
add_test(NAME sim_cli_rejects_bad_argument
         COMMAND canopy-sim --preset simple --seed not-a-number --frames 1
                 --output ${CMAKE_CURRENT_BINARY_DIR}/cli_bad)
set_tests_properties(sim_cli_writes_sequence sim_cli_rejects_bad_argument PROPERTIES LABELS sim)
# Passes only if the error message names the bad argument.
set_tests_properties(sim_cli_rejects_bad_argument PROPERTIES
                     PASS_REGULAR_EXPRESSION "--seed: expected an integer")

# Contact sheet of sequences (docs/images/presets.png).
add_executable(canopy-contact-sheet tools/contact_sheet.cpp)
target_link_libraries(canopy-contact-sheet PRIVATE canopy_sequence opencv_imgproc opencv_imgcodecs
                                                   canopy_tool_cli)
