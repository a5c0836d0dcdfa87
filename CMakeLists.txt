# Canopy: near-range terrain perception service. Top-level build.
cmake_minimum_required(VERSION 3.25)
project(canopy VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# Every executable lands in build/bin/.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# CANOPY_SANITIZE: "" (none), "address" (ASan+UBSan) or "thread" (TSan).
set(CANOPY_SANITIZE "" CACHE STRING "Sanitizer build: '', 'address' or 'thread'")
if(CANOPY_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(CANOPY_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# Warnings are errors in our code; third-party headers come in as SYSTEM.
add_compile_options(-Wall -Wextra -Wpedantic -Werror -Wshadow -Wnon-virtual-dtor
                    -Wold-style-cast -Wcast-align -Woverloaded-virtual
                    -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough)

# CANOPY_FUZZ: libFuzzer targets in tests/fuzz (clang only, build-fuzz/). All
# code is coverage-instrumented with ASan+UBSan; tests/fuzz adds the
# libFuzzer main at link time. Build only the fuzz_* targets in such a tree.
# Clang warns where GCC does not: -Werror is the GCC build's job here, and
# tests/fuzz turns it back on for its own sources.
option(CANOPY_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(CANOPY_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -Wno-error)
  add_link_options(-fsanitize=address,undefined)
endif()
# C (idlc output) gets the warnings that make sense for C.
set(CMAKE_C_FLAGS "${CMAKE_C_FLAGS} -Wno-pedantic")

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(CycloneDDS REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(DC1394 REQUIRED IMPORTED_TARGET libdc1394-2)

include(GNUInstallDirs)
enable_testing()

# The bottom layer first: canopy_common (algo/common/CMakeLists.txt says why).
add_subdirectory(algo/common)
add_subdirectory(dds_idl)
add_subdirectory(algo)
add_subdirectory(drivers)
add_subdirectory(firmware_service)
add_subdirectory(tests)
add_subdirectory(deploy)
