add_executable(test_replay_source test_replay_source.cpp)
target_link_libraries(test_replay_source PRIVATE canopy_drivers opencv_imgcodecs GTest::gtest_main)
gtest_discover_tests(test_replay_source PROPERTIES LABELS tsan)

# Bumblebee2Source against the simulated camera; renders its scene with canopy_sim.
add_executable(test_bumblebee2_source test_bumblebee2_source.cpp)
target_link_libraries(test_bumblebee2_source PRIVATE canopy_drivers canopy_sim GTest::gtest_main)
gtest_discover_tests(test_bumblebee2_source PROPERTIES LABELS "drivers;unit;tsan" DISCOVERY_TIMEOUT 30)

# Issue 19: Format7 packet size (shortest transfer), the sim's exposure + transfer model, no camera at start.
add_executable(test_bumblebee2_transfer test_bumblebee2_transfer.cpp)
target_link_libraries(test_bumblebee2_transfer PRIVATE canopy_drivers GTest::gtest_main)
gtest_discover_tests(test_bumblebee2_transfer PROPERTIES LABELS "drivers;unit;tsan" DISCOVERY_TIMEOUT 30)

# canopy-calibrate on Debian's opencv-doc chessboard set (package opencv-doc).
add_executable(test_stereo_calibration test_stereo_calibration.cpp)
target_link_libraries(test_stereo_calibration PRIVATE canopy_stereo_calibration canopy_service
                                                      GTest::gtest_main)
gtest_discover_tests(test_stereo_calibration PROPERTIES LABELS "drivers;unit" DISCOVERY_TIMEOUT 30)
add_test(NAME calibrate_cli_rejects_bad_argument COMMAND canopy-calibrate --square-m nope --output x)
set_tests_properties(calibrate_cli_rejects_bad_argument PROPERTIES LABELS "drivers;unit"
                     PASS_REGULAR_EXPRESSION "--square-m: expected a number of metres, got 'nope'")
# Issue 19: the square size sets the scale of every range, so it has no default.
add_test(NAME calibrate_cli_requires_square_m
         COMMAND canopy-calibrate --output x --pair l.png r.png)
set_tests_properties(calibrate_cli_requires_square_m PROPERTIES LABELS "drivers;unit"
                     PASS_REGULAR_EXPRESSION "--square-m METRES is required")
add_test(NAME calibrate_cli_rejects_square_in_mm COMMAND canopy-calibrate --square-m 25 --output x)
set_tests_properties(calibrate_cli_rejects_square_in_mm PROPERTIES LABELS "drivers;unit"
                     PASS_REGULAR_EXPRESSION "--square-m: 25 m is not a plausible chessboard square")
add_test(NAME calibrate_cli_rejects_nan_square COMMAND canopy-calibrate --square-m nan --output x)
set_tests_properties(calibrate_cli_rejects_nan_square PROPERTIES LABELS "drivers;unit"
                     PASS_REGULAR_EXPRESSION "--square-m: expected a number of metres, got 'nan'")
add_test(NAME calibrate_cli_opencv_chessboards
         COMMAND canopy-calibrate --square-m 0.025
                 --image-list /usr/share/doc/opencv-doc/examples/data/stereo_calib.xml
                 --output ${CMAKE_CURRENT_BINARY_DIR}/opencv_chessboard_calibration.yaml)
set_tests_properties(calibrate_cli_opencv_chessboards PROPERTIES LABELS "drivers;unit"
                     PASS_REGULAR_EXPRESSION "RMS reprojection error 0\\.[0-9]+ px")

# Issue 19: canopy-calibrate --from-camera-info / --to-camera-info (ROS camera_info YAML).
add_executable(test_camera_info test_camera_info.cpp)
target_link_libraries(test_camera_info PRIVATE canopy_camera_info canopy_service GTest::gtest_main)
target_compile_definitions(test_camera_info PRIVATE
    CANOPY_DEFAULT_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_dependencies(test_camera_info canopy-calibrate)
gtest_discover_tests(test_camera_info PROPERTIES LABELS "drivers;unit" DISCOVERY_TIMEOUT 30)
add_test(NAME calibrate_cli_help_lists_camera_info COMMAND canopy-calibrate --help)
set_tests_properties(calibrate_cli_help_lists_camera_info PROPERTIES LABELS "drivers;unit"
                     PASS_REGULAR_EXPRESSION "--from-camera-info LEFT.yaml RIGHT.yaml --output FILE.*--to-camera-info FILE --output-dir DIR")
add_test(NAME calibrate_cli_from_camera_info_needs_output
         COMMAND canopy-calibrate --from-camera-info left.yaml right.yaml)
set_tests_properties(calibrate_cli_from_camera_info_needs_output PROPERTIES LABELS "drivers;unit"
                     PASS_REGULAR_EXPRESSION "--from-camera-info needs --output FILE")
add_test(NAME calibrate_cli_to_camera_info_needs_output_dir
         COMMAND canopy-calibrate --to-camera-info stereo.yaml --output x)
set_tests_properties(calibrate_cli_to_camera_info_needs_output_dir PROPERTIES LABELS "drivers;unit"
                     PASS_REGULAR_EXPRESSION "--to-camera-info writes --output-dir DIR")
add_test(NAME calibrate_cli_camera_info_refuses_square_m
         COMMAND canopy-calibrate --from-camera-info l.yaml r.yaml --output x --square-m 0.025)
set_tests_properties(calibrate_cli_camera_info_refuses_square_m PROPERTIES LABELS "drivers;unit"
                     PASS_REGULAR_EXPRESSION "do not apply to --from-camera-info")

# Issue 19: bad numbers in sequence.yaml and calibration files are refused, naming file, key and value.
add_executable(test_input_validation test_input_validation.cpp)
target_link_libraries(test_input_validation PRIVATE canopy_stereo_calibration canopy_service
                                                    opencv_imgcodecs GTest::gtest_main)
gtest_discover_tests(test_input_validation PROPERTIES LABELS "drivers;unit" DISCOVERY_TIMEOUT 30)

# A real Bumblebee2 when attached; exit 77 = skipped otherwise.
add_executable(test_bumblebee2_hardware test_bumblebee2_hardware.cpp)
target_link_libraries(test_bumblebee2_hardware PRIVATE canopy_drivers)
add_test(NAME bumblebee2_hardware COMMAND test_bumblebee2_hardware)
set_tests_properties(bumblebee2_hardware PROPERTIES LABELS "drivers;hardware" SKIP_RETURN_CODE 77
                     TIMEOUT 60)

# canopyd on the simulated camera with a fault schedule (real child process, NOTIFY_SOCKET, DDS).
add_executable(test_daemon_sim_camera test_daemon_sim_camera.cpp)
target_link_libraries(test_daemon_sim_camera PRIVATE canopy_test_dds_domains canopy_sim GTest::gtest_main)
target_compile_definitions(test_daemon_sim_camera PRIVATE
    CANOPY_DEFAULT_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    CANOPY_DEFAULT_CYCLONEDDS_URI="${CANOPY_LOOPBACK_URI}")
add_dependencies(test_daemon_sim_camera canopyd)
gtest_discover_tests(test_daemon_sim_camera
  PROPERTIES LABELS "drivers;integration" TIMEOUT 120 DISCOVERY_TIMEOUT 30)

# The raw Bumblebee2 frame conversion (drivers/src/bumblebee_raw.cpp) on simulated frames.
add_executable(test_bumblebee_raw test_bumblebee_raw.cpp)
target_link_libraries(test_bumblebee_raw PRIVATE canopy_sim GTest::gtest_main)
gtest_discover_tests(test_bumblebee_raw PROPERTIES LABELS sim DISCOVERY_TIMEOUT 30)
