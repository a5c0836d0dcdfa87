# firmware_service: canopyd and the tools that wire sources, perception and DDS together.
add_subdirectory(dds)
