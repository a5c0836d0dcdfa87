# canopy_common: the bottom layer shared by algo/, drivers/ and
# firmware_service/ (Result, clock, log, class ids, the SPSC ring, the futex
# wake-up, the newest-wins mailbox, POSIX call wrapping, regular-file reads).
# Header-only, C++ standard library and POSIX only: no OpenCV, no driver,
# DDS or systemd header may be included from here.
add_library(canopy_common INTERFACE)
target_include_directories(canopy_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(canopy_common INTERFACE Threads::Threads)
