# tests/fuzz: libFuzzer targets for the readers of untrusted input (issue 7).
# Built only in a clang tree configured with -DCANOPY_FUZZ=ON (build-fuzz/,
# see tests/run.sh --fuzz); the top-level CMakeLists instruments everything
# with -fsanitize=fuzzer-no-link,address,undefined, here the targets get
# libFuzzer's main. ctest -L fuzz replays the seeds and the regression inputs.
# The semantic fuzzer (semantic/, canopyd end to end) is for the normal trees
# (g++, ASan); tests/run.sh --fuzz runs it from build/.
if(NOT CANOPY_FUZZ)
  add_subdirectory(semantic)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CANOPY_FUZZ needs clang (libFuzzer): CC=clang CXX=clang++")
endif()

set(CANOPY_FUZZ_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/seeds)

# The daemon's readers without the rest of canopy_service (no DDS, systemd):
# canopy_service_config (the config parser and what it calls) and the
# calibration reader.

# name -> libraries
set(canopy_fuzz_targets config calibration sequence_yaml timestamps frame_png bumblebee_raw)
set(canopy_fuzz_libs_config canopy_service_config)
set(canopy_fuzz_libs_calibration canopy_service_config canopy_stereo_calibration)
set(canopy_fuzz_libs_sequence_yaml canopy_sequence)
set(canopy_fuzz_libs_timestamps canopy_sequence)
set(canopy_fuzz_libs_frame_png canopy_sequence)
set(canopy_fuzz_libs_bumblebee_raw canopy_bumblebee_raw)

add_executable(fuzz_seed_gen fuzz_seed_gen.cpp)
target_compile_options(fuzz_seed_gen PRIVATE -Werror)
target_link_libraries(fuzz_seed_gen PRIVATE canopy_sequence canopy_stereo_calibration
                                            canopy_bumblebee_raw opencv_imgcodecs canopy_tool_cli)
add_test(NAME fuzz.seeds COMMAND fuzz_seed_gen ${CANOPY_FUZZ_SEEDS})
set_tests_properties(fuzz.seeds PROPERTIES FIXTURES_SETUP fuzz_seeds LABELS fuzz)

add_custom_target(canopy_fuzz)  # all fuzz targets: cmake --build build-fuzz --target canopy_fuzz
add_dependencies(canopy_fuzz fuzz_seed_gen)
foreach(name IN LISTS canopy_fuzz_targets)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${canopy_fuzz_libs_${name}})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_options(fuzz_${name} PRIVATE -Werror)
  add_dependencies(canopy_fuzz fuzz_${name})
  # Replays every seed and regression input once (-runs=0): each must pass.
  set(inputs ${CANOPY_FUZZ_SEEDS}/${name})
  foreach(dir seeds regressions)
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${name})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/${name})
    endif()
  endforeach()
  if(name STREQUAL "config")
    list(APPEND inputs ${PROJECT_SOURCE_DIR}/deploy/config)
  endif()
  add_test(NAME fuzz.replay.${name} COMMAND fuzz_${name} -runs=0 ${inputs})
  set_tests_properties(fuzz.replay.${name} PROPERTIES FIXTURES_REQUIRED fuzz_seeds LABELS fuzz
                       TIMEOUT 120)
endforeach()
