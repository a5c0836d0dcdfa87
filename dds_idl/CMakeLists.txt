# dds_idl: the wire contracts. idlc turns canopy.idl into C types + topic
# descriptors; only firmware_service/dds (target canopy_dds) may include them.
idlc_generate(TARGET canopy_idl_generated
  FILES ${CMAKE_CURRENT_SOURCE_DIR}/canopy.idl ${CMAKE_CURRENT_SOURCE_DIR}/ros2_nav_msgs.idl
        ${CMAKE_CURRENT_SOURCE_DIR}/ros2_visualization_msgs.idl
  DEFAULT_EXTENSIBILITY final)

# The top-level C++-only warning flags make cc1 warn on C files: drop them for
# this folder (sanitizer flags stay).
get_directory_property(_canopy_idl_options COMPILE_OPTIONS)
list(REMOVE_ITEM _canopy_idl_options -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual)
set_directory_properties(PROPERTIES COMPILE_OPTIONS "${_canopy_idl_options}")

# Generated C is compiled once, here, with warnings off (it is not our code);
# the header directory is SYSTEM so including it does not trip our -Werror.
add_library(canopy_idl STATIC)
target_link_libraries(canopy_idl PRIVATE canopy_idl_generated PUBLIC CycloneDDS::ddsc)
target_include_directories(canopy_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_compile_options(canopy_idl PRIVATE -w -Wno-error)
