# drivers: frame sources (replay, simulated Bumblebee2, dc1394) and sequence I/O.
add_library(canopy_sequence
  src/sequence.cpp
)
target_include_directories(canopy_sequence PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                  ${PROJECT_SOURCE_DIR}/algo/include)
target_link_libraries(canopy_sequence PUBLIC opencv_core opencv_imgcodecs)
