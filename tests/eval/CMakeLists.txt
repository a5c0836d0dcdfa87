# canopy-eval: the scorer. Library canopy_eval (arithmetic, report, plots),
# executable canopy-eval, and its tests (LABELS eval).
add_library(canopy_eval
  src/disparity_metrics.cpp
  src/label_metrics.cpp
  src/middlebury.cpp
  src/plots.cpp
  src/report.cpp
  src/scene.cpp
  src/scene_objects.cpp
  src/sequence_eval.cpp
  src/stats.cpp
  src/summary.cpp
  src/trunk_objects.cpp
)
target_include_directories(canopy_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(canopy_eval PUBLIC canopy_sequence opencv_core opencv_imgproc opencv_imgcodecs
                                  PRIVATE nlohmann_json::nlohmann_json)

add_executable(canopy-eval src/main.cpp)
target_link_libraries(canopy-eval PRIVATE canopy_eval canopy_tool_progress canopy_tool_cli)

# Tests (LABELS eval). The Middlebury tests skip when the shared data is absent.
set(CANOPY_MIDDLEBURY_ROOT "/work/shared/data/middlebury-v2" CACHE PATH "Middlebury v2 scenes for the eval tests")

add_executable(test_eval_metrics test/test_eval_metrics.cpp test/test_eval_middlebury.cpp
                                 test/test_eval_confusion.cpp test/test_eval_scene.cpp
                                 test/test_eval_summary.cpp)
target_link_libraries(test_eval_metrics PRIVATE canopy_eval GTest::gtest_main)
target_compile_definitions(test_eval_metrics PRIVATE CANOPY_MIDDLEBURY_ROOT="${CANOPY_MIDDLEBURY_ROOT}")
gtest_discover_tests(test_eval_metrics PROPERTIES LABELS eval)

add_executable(test_eval_cli test/test_eval_cli.cpp)
target_link_libraries(test_eval_cli PRIVATE canopy_eval GTest::gtest_main)
target_compile_definitions(test_eval_cli PRIVATE CANOPY_EVAL_BIN="$<TARGET_FILE:canopy-eval>"
                                                 CANOPY_MIDDLEBURY_ROOT="${CANOPY_MIDDLEBURY_ROOT}")
add_dependencies(test_eval_cli canopy-eval)
gtest_discover_tests(test_eval_cli PROPERTIES LABELS eval)

# canopy-stereo: the project's disparity stage on Middlebury v2, scored by
# canopy-eval (regression label; skipped without the shared data).
add_executable(canopy-stereo tools/canopy_stereo.cpp)
target_link_libraries(canopy-stereo PRIVATE canopy_algo canopy_sequence opencv_imgcodecs canopy_tool_cli)
if(EXISTS ${CANOPY_MIDDLEBURY_ROOT})
  foreach(alg bm sgbm sgbm3way sgm)
    set(dir ${CMAKE_BINARY_DIR}/regression/middlebury-${alg})
    add_test(NAME regression.middlebury.${alg}
             COMMAND sh -c "$<TARGET_FILE:canopy-stereo> --middlebury ${CANOPY_MIDDLEBURY_ROOT} --output ${dir} --algorithm ${alg} && $<TARGET_FILE:canopy-eval> --middlebury ${CANOPY_MIDDLEBURY_ROOT} --result ${dir} --json ${dir}.json > ${dir}.txt && cat ${dir}.txt && grep mean/nonocc ${dir}.txt | awk '{print \"middlebury ${alg} nonocc mean: bad1_all=\" $3 \"% bad1_valid=\" $5 \"% density=\" $7 \"%\"}' > ${dir}.summary.txt")
    set_tests_properties(regression.middlebury.${alg} PROPERTIES LABELS regression TIMEOUT 300)
  endforeach()
endif()
