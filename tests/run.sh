#!/usr/bin/env bash
# Installs dependencies, builds, and runs the whole Canopy test suite with ctest.
#   tests/run.sh                      full suite, RelWithDebInfo build in build/
#   tests/run.sh --sanitize address   ASan+UBSan build in build-asan/, unit + integration subset
#   tests/run.sh --sanitize thread    TSan build in build-tsan/, threaded subset
#   tests/run.sh --lint               clang-format check and clang-tidy on every non-test source
#   tests/run.sh --fuzz [SECONDS]     libFuzzer build in build-fuzz/ (clang), each target SECONDS (20),
#                                     then the semantic fuzzer from build/ for SECONDS
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
mode=${1:-}

case "$mode" in
  "")
    "$root/deploy/build.sh" "$root/build"
    status=0
    ctest --test-dir "$root/build" --output-on-failure -j2 --timeout 600 || status=$?
    if compgen -G "$root/build/regression/*.summary.txt" > /dev/null; then
      echo "== regression metrics (canopy-eval over canopy-sim presets) =="
      cat "$root/build/regression/"*.summary.txt
    fi
    exit "$status"
    ;;
  --sanitize)
    kind=${2:?"--sanitize needs address or thread"}
    case "$kind" in
      address) dir=build-asan; labels='service|integration|tsan|drivers|sim|eval|algo|dds|fixture' ;;
      thread)  dir=build-tsan; labels='tsan|fixture'
               export CANOPY_BUILD_TARGETS="canopy-sim test_spsc_ring test_replay_source test_engine" ;;
      *) echo "tests/run.sh: --sanitize takes address or thread" >&2; exit 2 ;;
    esac
    "$root/deploy/build.sh" "$root/$dir" -DCANOPY_SANITIZE="$kind"
    export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1
    export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$root/tests/tsan.supp"
    ctest --test-dir "$root/$dir" --output-on-failure -j2 --timeout 900 -L "$labels" -LE 'alloc|bench'
    ;;
  --lint)
    "$root/deploy/install-deps.sh"
    mapfile -t files < <(cd "$root" && git ls-files '*.cpp' '*.h')
    (cd "$root" && clang-format --dry-run --Werror "${files[@]}")
    echo "clang-format: ${#files[@]} files clean"
    # clang-tidy (.clang-tidy) over every non-test source (algo, drivers, the
    # service, the DDS adapter and their tools), warnings as errors, two at a
    # time; needs build/compile_commands.json from the main build.
    [ -f "$root/build/compile_commands.json" ] || "$root/deploy/build.sh" "$root/build"
    mapfile -t tidy < <(cd "$root" && git ls-files 'algo/*.cpp' 'drivers/*.cpp' 'firmware_service/*.cpp')
    (cd "$root" && printf '%s\0' "${tidy[@]}" |
       xargs -0 -P2 -n4 clang-tidy -p build --quiet --warnings-as-errors='*' 2>/dev/null)
    echo "clang-tidy: ${#tidy[@]} files clean"
    ;;
  --fuzz)
    # libFuzzer targets (tests/fuzz/): clang build in build-fuzz/ with
    # ASan+UBSan, ctest -L fuzz replays seeds and regression inputs, then each
    # target fuzzes for SECONDS (default 20) from a corpus kept in
    # build-fuzz/fuzz-corpus/<target>; crashes land in build-fuzz/fuzz-artifacts/.
    seconds=${2:-20}
    if ! [[ "$seconds" =~ ^[0-9]+$ ]]; then
      echo "tests/run.sh: --fuzz takes a number of seconds per target" >&2
      exit 2
    fi
    dir=$root/build-fuzz
    CC=clang CXX=clang++ CANOPY_BUILD_TARGETS=canopy_fuzz "$root/deploy/build.sh" "$dir" -DCANOPY_FUZZ=ON
    export ASAN_OPTIONS=abort_on_error=1
    export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    ctest --test-dir "$dir" --output-on-failure -L fuzz --timeout 300
    mkdir -p "$dir/fuzz-artifacts"
    status=0
    for target in config calibration sequence_yaml timestamps frame_png bumblebee_raw; do
      corpus=$dir/fuzz-corpus/$target
      log=$dir/fuzz-artifacts/$target.log
      mkdir -p "$corpus"
      inputs=("$corpus" "$dir/tests/fuzz/seeds/$target")
      for extra in "$root/tests/fuzz/seeds/$target" "$root/tests/fuzz/regressions/$target"; do
        [ -d "$extra" ] && inputs+=("$extra")
      done
      maxLen=()
      [ "$target" = bumblebee_raw ] && maxLen=(-max_len=8192)  # frames up to ~64x64 px
      if ! "$dir/bin/fuzz_$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
             -print_final_stats=1 "${maxLen[@]}" -artifact_prefix="$dir/fuzz-artifacts/$target-" \
             "${inputs[@]}" > "$log" 2>&1; then
        status=1
        tail -n 60 "$log"
        echo "fuzz_$target: FAILED (log $log, reproducer in $dir/fuzz-artifacts/)"
      fi
      execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
      echo "fuzz_$target: ${execs:-0} executions in ${seconds} s, corpus $(find "$corpus" -type f | wc -l) inputs"
    done
    # The semantic fuzzer (tests/fuzz/semantic): generated configs and
    # sequence files through canopyd --check-config and a short replay, for
    # SECONDS. It runs canopyd itself, so it runs from the normal g++ build
    # (build/, which tests/run.sh makes first in CI; brought up to date here),
    # not from the libFuzzer tree. Failing cases stay in
    # build-fuzz/fuzz-artifacts/semantic/seed-N/case-M.
    main=$root/build
    CANOPY_BUILD_TARGETS="canopyd canopy-sim canopy-config-fuzz" "$root/deploy/build.sh" "$main"
    seq=$main/testdata/moderate-320
    [ -f "$seq/sequence.yaml" ] || "$main/bin/canopy-sim" --preset moderate --seed 7 --frames 24 \
                                     --width 320 --height 240 --output "$seq"
    log=$dir/fuzz-artifacts/semantic.log
    if ! "$main/bin/canopy-config-fuzz" --cases 1000000 --max-seconds "$seconds" --sequence "$seq" \
           --out "$dir/fuzz-artifacts/semantic" > "$log" 2>&1; then
      status=1
      grep -A 60 '=== FAILURE' "$log" | head -n 200
      echo "canopy-config-fuzz: FAILED (log $log)"
    fi
    tail -n 1 "$log"
    exit "$status"
    ;;
  *)
    echo "usage: tests/run.sh [--sanitize address|thread | --lint | --fuzz [SECONDS]]" >&2
    exit 2
    ;;
esac
