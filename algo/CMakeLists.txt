# algo: frames in, labels and maps out. OpenCV only; no driver, DDS or systemd headers.
add_library(canopy_algo
  src/block_matcher.cpp
  src/disparity.cpp
  src/grid_mapper.cpp
  src/ground_fill.cpp
  src/ground_fit.cpp
  src/ground_kmeans.cpp
  src/ground_profile.cpp
  src/ground_geometry.cpp
  src/labeler.cpp
  src/pipeline.cpp
  src/rectifier.cpp
  src/trunk_detector.cpp
  src/vdisparity.cpp
  src/water.cpp
)
target_include_directories(canopy_algo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_algo PUBLIC canopy_common opencv_core opencv_imgproc opencv_calib3d)
# The per-pixel loops (the matcher's over disparity, box sums, morphology,
# colour and mask passes) are written to be vectorised, which GCC does at
# -O3 only (its -O2 cost model leaves loops with runtime alias checks
# scalar). -O3 keeps IEEE semantics: results are bit-identical to -O2.
target_compile_options(canopy_algo PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)
