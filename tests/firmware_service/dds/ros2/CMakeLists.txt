# The ROS 2-shaped reference types (ros2_reference.idl), compiled into the
# test helper ros2-grid-probe only: it must not link canopy_dds, whose
# dds_idl/ros2_nav_msgs.idl defines the same C symbols. ROS 2 IDL has no
# extensibility annotations and rosidl types are final: pin it.
idlc_generate(TARGET canopy_ros2_reference_generated
  FILES ${CMAKE_CURRENT_SOURCE_DIR}/ros2_reference.idl
  DEFAULT_EXTENSIBILITY final)

# Generated C: drop the C++-only warning flags, as dds_idl/ does.
get_directory_property(_ros2_ref_options COMPILE_OPTIONS)
list(REMOVE_ITEM _ros2_ref_options -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual)
set_directory_properties(PROPERTIES COMPILE_OPTIONS "${_ros2_ref_options}")

add_library(canopy_ros2_reference_idl STATIC)
target_link_libraries(canopy_ros2_reference_idl PRIVATE canopy_ros2_reference_generated
                                                PUBLIC CycloneDDS::ddsc)
target_include_directories(canopy_ros2_reference_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_compile_options(canopy_ros2_reference_idl PRIVATE -w -Wno-error)
