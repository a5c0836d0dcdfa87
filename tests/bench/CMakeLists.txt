# canopy-bench: pipeline latency / accuracy benchmark (lands in build/bin/).
add_executable(canopy-bench canopy_bench.cpp)
target_link_libraries(canopy-bench PRIVATE canopy_algo_internals canopy_algo_testscene canopy_sequence
                      opencv_calib3d opencv_imgproc Threads::Threads canopy_tool_cli)
# Render scenes with canopy_sim when that library is part of the build.
option(CANOPY_BENCH_USE_SIM "canopy-bench: render inputs with canopy_sim (--sim PRESET)" ON)
if(CANOPY_BENCH_USE_SIM AND TARGET canopy_sim)
  target_link_libraries(canopy-bench PRIVATE canopy_sim)
  target_compile_definitions(canopy-bench PRIVATE CANOPY_BENCH_HAVE_SIM)
endif()

# Smoke test: the bench runs end to end on its built-in scene (few frames).
add_test(NAME bench_smoke COMMAND canopy-bench --frames 4 --distinct 1)
set_tests_properties(bench_smoke PROPERTIES LABELS "bench" TIMEOUT 120)
