# Regression suite: render a fixed set of seeded sequences per preset with
# canopy-sim, run canopy-replay and canopy-eval, print the per-class metrics
# and fail below the floors in floors.cmake (raise them as the stack improves).
set(CANOPY_REGRESSION_DIR ${CMAKE_BINARY_DIR}/regression)
set(CANOPY_REGRESSION_PRESETS simple moderate complex standing-water running-water backlit)
foreach(preset IN LISTS CANOPY_REGRESSION_PRESETS)
  add_test(NAME regression.${preset}
           COMMAND ${CMAKE_COMMAND}
                   -DPRESET=${preset}
                   -DBIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                   -DWORK_DIR=${CANOPY_REGRESSION_DIR}
                   -DFLOORS=${CMAKE_CURRENT_SOURCE_DIR}/floors.cmake
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_regression.cmake)
  # Both cores (the sim renders with 2 threads): ctest runs nothing beside
  # it, so the timing-sensitive DDS and daemon tests never share the CPU
  # with a regression run.
  set_tests_properties(regression.${preset} PROPERTIES LABELS "regression" TIMEOUT 600
                                                       PROCESSORS 2)
endforeach()

# The random world: seeds drawn when the test runs (printed; replay with
# CANOPY_RANDOM_SEEDS="a b c"), floors in floors.cmake (CANOPY_FLOORS_random).
add_test(NAME regression.random
         COMMAND ${CMAKE_COMMAND}
                 -DPRESET=random
                 -DBIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
                 -DWORK_DIR=${CANOPY_REGRESSION_DIR}
                 -DFLOORS=${CMAKE_CURRENT_SOURCE_DIR}/floors.cmake
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_regression.cmake)
set_tests_properties(regression.random PROPERTIES LABELS "regression" TIMEOUT 120 PROCESSORS 2)
