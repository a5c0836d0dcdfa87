# algo: frames in, labels and maps out. OpenCV only; no driver, DDS or systemd headers.

# algo/include on its own, for code that uses algo's header-only types
# (TerrainGrid) without the perception code: the DDS adapter and
# canopy-view's map image. canopy_algo exposes the same root.
add_library(canopy_algo_headers INTERFACE)
target_include_directories(canopy_algo_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_algo_headers INTERFACE canopy_common)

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
  src/obstacle_clusterer.cpp
  src/pipeline.cpp
  src/rectifier.cpp
  src/sgm_matcher.cpp
  src/trunk_detector.cpp
  src/trunks/edge_fit.cpp
  src/trunks/labelling.cpp
  src/trunks/merge.cpp
  src/trunks/region_growing.cpp
  src/trunks/shape_test.cpp
  src/trunks/thesis_columns.cpp
  src/trunks/tracking.cpp
  src/trunks/verification.cpp
  src/vdisparity.cpp
  src/water.cpp
)
target_link_libraries(canopy_algo PUBLIC canopy_algo_headers opencv_core opencv_imgproc opencv_calib3d)
# The stages' private headers (src/trunks/*.h) by their folder: "trunks/...".
target_include_directories(canopy_algo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The per-pixel loops (the matcher's over disparity, box sums, morphology,
# colour and mask passes) are written to be vectorised, which GCC does at
# -O3 only (its -O2 cost model leaves loops with runtime alias checks
# scalar). -O3 keeps IEEE semantics: results are bit-identical to -O2.
target_compile_options(canopy_algo PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)

# algo's private headers (algo/src/*.h: the block matcher's per-instruction-
# set kernels), for the white-box disparity test and canopy-bench only.
# Nothing else links this: the public API is canopy_algo.
add_library(canopy_algo_internals INTERFACE)
target_include_directories(canopy_algo_internals INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(canopy_algo_internals INTERFACE canopy_algo)
