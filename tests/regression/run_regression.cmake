# One preset of the regression suite (invoked by ctest, see CMakeLists.txt).
# Inputs: PRESET, BIN_DIR, WORK_DIR, FLOORS.
# PRESET "random": CANOPY_RANDOM_SEED_COUNT seeds of canopy-sim's random world
# drawn now (printed; the environment's CANOPY_RANDOM_SEEDS="a b c" replays a
# draw), CANOPY_RANDOM_FRAMES frames each; a figure a draw does not define (no
# water, no obstacle in range) is noted, not failed.
cmake_minimum_required(VERSION 3.25)
include(${FLOORS})

set(seeds ${CANOPY_REGRESSION_SEEDS})
set(frames ${CANOPY_REGRESSION_FRAMES})
if(PRESET STREQUAL "random")
  set(frames ${CANOPY_RANDOM_FRAMES})
  if(DEFINED ENV{CANOPY_RANDOM_SEEDS} AND NOT "$ENV{CANOPY_RANDOM_SEEDS}" STREQUAL "")
    string(REPLACE " " ";" seeds "$ENV{CANOPY_RANDOM_SEEDS}")
  else()
    set(seeds)
    foreach(i RANGE 1 ${CANOPY_RANDOM_SEED_COUNT})
      string(RANDOM LENGTH 1 ALPHABET 123456789 lead)
      string(RANDOM LENGTH 8 ALPHABET 0123456789 rest)
      list(APPEND seeds "${lead}${rest}")
    endforeach()
  endif()
  string(REPLACE ";" " " seed_text "${seeds}")
  message("regression random: seeds ${seed_text} (replay: CANOPY_RANDOM_SEEDS=\"${seed_text}\" "
          "ctest --test-dir build -R regression.random)")
endif()
set(truths)
set(results)
foreach(seed IN LISTS seeds)
  set(seq ${WORK_DIR}/${PRESET}-${seed})
  set(out ${WORK_DIR}/${PRESET}-${seed}-result)
  file(REMOVE_RECURSE ${seq} ${out})
  execute_process(COMMAND ${BIN_DIR}/canopy-sim --preset ${PRESET} --seed ${seed}
                          --frames ${frames} --output ${seq} --threads 2
                  RESULT_VARIABLE rc OUTPUT_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "canopy-sim failed for ${PRESET} seed ${seed}: ${rc}")
  endif()
  execute_process(COMMAND ${BIN_DIR}/canopy-replay --input ${seq} --output ${out}
                  RESULT_VARIABLE rc OUTPUT_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "canopy-replay failed for ${PRESET} seed ${seed}: ${rc}")
  endif()
  list(APPEND truths ${seq})
  list(APPEND results ${out})
endforeach()

set(json ${WORK_DIR}/${PRESET}.json)
execute_process(COMMAND ${BIN_DIR}/canopy-eval --truth ${truths} --result ${results} --max-range 7
                        --json ${json} --plots ${WORK_DIR}/${PRESET}-plots
                RESULT_VARIABLE rc OUTPUT_VARIABLE table)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "canopy-eval failed for ${PRESET}: ${rc}\n${table}")
endif()
file(READ ${json} text)

# within[] index of a range summary: 0 = 7 m, 1 = 8 m, 2 = 10 m. Class
# "trunks": the trunk objects' scores (within index 0: the --max-range).
# Class "confusion": the hazard figures of that summary. Classes "obstacles"
# and "negative_obstacles": the obstacle objects, index into their ranges
# (obstacles 0 = 5 m, 1 = 7 m; negative 0 = 5 m).
function(rate class within key out)
  if(class STREQUAL "trunks")
    string(JSON v ERROR_VARIABLE err GET "${text}" trunks ${key})
  elseif(class STREQUAL "confusion")
    string(JSON v ERROR_VARIABLE err GET "${text}" confusion within ${within} ${key})
  elseif(class STREQUAL "obstacles" OR class STREQUAL "negative_obstacles")
    string(JSON v ERROR_VARIABLE err GET "${text}" objects ${class} ${within} ${key})
  else()
    string(JSON v ERROR_VARIABLE err GET "${text}" classes ${class} within ${within} ${key})
  endif()
  if(err OR v STREQUAL "" OR v STREQUAL "null" OR v STREQUAL "NOTFOUND")
    set(v "nan")
  endif()
  set(${out} ${v} PARENT_SCOPE)
endfunction()

set(summary "regression ${PRESET} (${frames} frames x seeds ${seeds}):")
set(failures "")
foreach(check IN LISTS CANOPY_FLOORS_${PRESET})
  # check = class:within_index:key:min|max:threshold
  string(REPLACE ":" ";" parts "${check}")
  list(GET parts 0 class)
  list(GET parts 1 within)
  list(GET parts 2 key)
  list(GET parts 3 bound)
  list(GET parts 4 threshold)
  rate(${class} ${within} ${key} value)
  if(class MATCHES "obstacles$")
    list(GET CANOPY_OBJECT_WITHIN_M ${within} metres)
  else()
    list(GET CANOPY_WITHIN_M ${within} metres)
  endif()
  string(APPEND summary " ${class}.${key}@${metres}m=${value}")
  if(value STREQUAL "nan" AND PRESET STREQUAL "random")
    string(APPEND summary "(undefined in this draw)")
  elseif(value STREQUAL "nan")
    string(APPEND failures "\n  ${class} ${key} within ${metres} m: undefined (no pixels?)")
  elseif(bound STREQUAL "min" AND value LESS threshold)
    string(APPEND failures "\n  ${class} ${key} within ${metres} m = ${value} < floor ${threshold}")
  elseif(bound STREQUAL "max" AND value GREATER threshold)
    string(APPEND failures "\n  ${class} ${key} within ${metres} m = ${value} > ceiling ${threshold}")
  endif()
endforeach()
file(WRITE ${WORK_DIR}/${PRESET}.summary.txt "${summary}\n")
message("${summary}")
if(failures)
  message(FATAL_ERROR "regression ${PRESET} below floors:${failures}\n${table}")
endif()
