#!/usr/bin/env bash
# Runs each libFuzzer target of tests/fuzz for N minutes (default 1), one after the
# other on one core, in a build of its own (build-fuzz/, clang; see tests/fuzz/README.md).
#
# Usage: bench/run_fuzzers.sh [minutes] [target ...]
#   targets: recording_csv csv_stream csv_differential calibration_json calibration_csv
#            placement ble_packet cobs (default: all)
# Environment: FUZZ_BUILD_DIR (default build-fuzz), FUZZ_WORK_DIR (default
#   $FUZZ_BUILD_DIR/fuzz-work), FUZZ_ARGS (extra libFuzzer flags, e.g. -max_len=65536).
#
# The seed corpus tests/fuzz/corpus/<target>/ is read, never written: new inputs go to
# $FUZZ_WORK_DIR/<target>/corpus (kept between runs and read again next time), any
# crash, leak, timeout or out-of-memory input to $FUZZ_WORK_DIR/<target>/crashes/, with
# the fuzzer's log in $FUZZ_WORK_DIR/<target>/log. To keep a crash as a regression test:
# copy it to tests/fuzz/regressions/<target>/ (the replay ctest runs it).
# Exit status: 0 when no target found anything, 1 otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."

minutes="${1:-1}"
shift || true
if ! [[ "$minutes" =~ ^[0-9]+([.][0-9]+)?$ ]] || [ "$(awk -v m="$minutes" 'BEGIN{print (m > 0)}')" != 1 ]; then
  echo "run_fuzzers: minutes must be a positive number, got '$minutes'" >&2
  exit 2
fi
all_targets=(recording_csv csv_stream csv_differential calibration_json calibration_csv placement
             ble_packet cobs)
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=("${all_targets[@]}"); fi
for t in "${targets[@]}"; do
  if [[ ! " ${all_targets[*]} " =~ " $t " ]]; then
    echo "run_fuzzers: unknown target '$t' (known: ${all_targets[*]})" >&2
    exit 2
  fi
done

build="${FUZZ_BUILD_DIR:-build-fuzz}"
work="${FUZZ_WORK_DIR:-$build/fuzz-work}"
seconds="$(awk -v m="$minutes" 'BEGIN{s = int(m * 60 + 0.5); print (s < 1 ? 1 : s)}')"

cmake -S . -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIMUCAL_FUZZ=ON -DIMUCAL_BUILD_TESTS=OFF \
  -DIMUCAL_BUILD_EXAMPLES=OFF -DIMUCAL_BUILD_BENCH=OFF -DIMUCAL_BUILD_DOCS=OFF > /dev/null
cmake --build "$build" -j2 --target imucal_fuzzers

found=()
for t in "${targets[@]}"; do
  dir="$work/$t"
  mkdir -p "$dir/corpus" "$dir/crashes"
  dict=()
  case "$t" in
    recording_csv|csv_stream|csv_differential) dict=(-dict=tests/fuzz/dict/csv.dict) ;;
    calibration_json|placement) dict=(-dict=tests/fuzz/dict/json.dict) ;;
    calibration_csv) dict=(-dict=tests/fuzz/dict/calibration_csv.dict) ;;
  esac
  before="$(find "$dir/crashes" -type f | wc -l)"
  echo "::: fuzz_$t for ${seconds}s (new inputs: $dir/corpus, crashes: $dir/crashes)"
  rc=0
  # shellcheck disable=SC2086
  "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$dir/crashes/" "${dict[@]}" ${FUZZ_ARGS:-} \
    "$dir/corpus" "tests/fuzz/corpus/$t" > "$dir/log" 2>&1 || rc=$?
  after="$(find "$dir/crashes" -type f | wc -l)"
  grep -E "^(stat::number_of_executed_units|stat::peak_rss_mb|stat::new_units_added)" "$dir/log" |
    sed 's/^/    /' || true
  if [ "$rc" -ne 0 ] || [ "$after" -gt "$before" ]; then
    echo "    FOUND SOMETHING (exit $rc): see $dir/log"
    grep -E "^(==[0-9]+==ERROR|SUMMARY|FUZZ PROPERTY VIOLATED|artifact_prefix|Test unit written)" \
      "$dir/log" | head -5 | sed 's/^/    /' || true
    found+=("$t")
  fi
done
if [ ${#found[@]} -gt 0 ]; then
  echo "run_fuzzers: findings in: ${found[*]}"
  exit 1
fi
echo "run_fuzzers: nothing found in ${targets[*]}"
