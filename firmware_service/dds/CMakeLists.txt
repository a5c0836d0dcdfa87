# canopy_dds: the one Cyclone DDS adapter. Only this target includes dds/dds.h
# or the idlc-generated headers; its public headers expose plain C++ types.
add_library(canopy_dds
  src/cyclone.cpp
  src/wire.cpp
  src/publisher.cpp
  src/config_check.cpp
  src/subscriber.cpp
)
target_include_directories(canopy_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# TerrainGrid and the common headers are header-only: no need to link canopy_algo.
target_link_libraries(canopy_dds PUBLIC canopy_algo_headers PRIVATE canopy_idl CycloneDDS::ddsc)
# TSan builds: Cyclone (and GDAL, behind OpenCV imgcodecs) are not
# instrumented, so TSan reports races inside them. Every executable that
# links canopy_dds compiles these suppressions in (INTERFACE source: a
# static archive member nobody references would be dropped by the linker).
# Programs that use Cyclone without canopy_dds link canopy_tsan_suppressions.
add_library(canopy_tsan_suppressions INTERFACE)
if(CANOPY_SANITIZE STREQUAL "thread")
  target_sources(canopy_tsan_suppressions INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src/tsan_suppressions.cpp)
endif()
target_link_libraries(canopy_dds INTERFACE canopy_tsan_suppressions)

# canopy-view: planner-side viewer/recorder of the two topics.
find_package(nlohmann_json 3 REQUIRED)
add_library(canopy_map_image STATIC tools/map_image.cpp)
target_include_directories(canopy_map_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_link_libraries(canopy_map_image PUBLIC canopy_dds canopy_algo_headers opencv_core opencv_imgproc)

add_executable(canopy-view tools/canopy_view.cpp)
target_link_libraries(canopy-view PRIVATE canopy_dds canopy_map_image opencv_imgcodecs canopy_tool_cli
                                          nlohmann_json::nlohmann_json)
install(TARGETS canopy-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# canopy-dds-bench: two-process publish-to-receive latency of every topic.
add_executable(canopy-dds-bench tools/canopy_dds_bench.cpp)
target_link_libraries(canopy-dds-bench PRIVATE canopy_dds canopy_tool_cli)
