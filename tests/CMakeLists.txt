# Tests mirror the source tree. Each folder owns its CMakeLists.
include(GoogleTest)
add_subdirectory(sim)
add_subdirectory(eval)
add_subdirectory(algo)
add_subdirectory(drivers)
add_subdirectory(dds)
add_subdirectory(firmware_service)
add_subdirectory(bench)
