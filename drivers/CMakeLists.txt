# drivers: frame sources (replay, simulated Bumblebee2, dc1394) and sequence I/O.
add_library(canopy_sequence
  src/sequence.cpp
)
target_include_directories(canopy_sequence PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_sequence PUBLIC canopy_common opencv_core opencv_imgcodecs)

# Frame sources behind the one FrameSource interface.
# Bumblebee2: one wrapper over libdc1394 (dc1394_bus.cpp, the only file that
# includes <dc1394/dc1394.h>), the simulated camera behind the same wrapper,
# and the source that drives either.
add_library(canopy_drivers
  src/replay_source.cpp
  src/dc1394_bus.cpp
  src/sim_bumblebee.cpp
  src/bumblebee2_source.cpp
)
target_include_directories(canopy_drivers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_drivers PUBLIC canopy_common canopy_sequence canopy_bumblebee_raw Threads::Threads
                                      PRIVATE PkgConfig::DC1394 opencv_imgproc)
add_library(canopy_bumblebee_raw src/bumblebee_raw.cpp)
target_include_directories(canopy_bumblebee_raw PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_bumblebee_raw PUBLIC canopy_common opencv_core opencv_imgproc)

# canopy-calibrate: chessboard stereo calibration (offline tool).
add_library(canopy_stereo_calibration src/stereo_calibration.cpp)
target_include_directories(canopy_stereo_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_stereo_calibration PUBLIC canopy_common opencv_core
                                                PRIVATE opencv_calib3d opencv_imgproc opencv_imgcodecs)
# ROS camera_info YAML <-> the OpenCV calibration (canopy-calibrate --from/--to-camera-info).
add_library(canopy_camera_info tools/camera_info.cpp)
target_include_directories(canopy_camera_info PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_link_libraries(canopy_camera_info PUBLIC canopy_sequence opencv_core PRIVATE opencv_calib3d)
add_executable(canopy-calibrate tools/canopy_calibrate.cpp)
target_link_libraries(canopy-calibrate PRIVATE canopy_stereo_calibration canopy_camera_info
                                               canopy_tool_cli)
install(TARGETS canopy-calibrate RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
