#!/usr/bin/env bash
# Runs examples/c/monitor_and_apply on a fixture written here: a sensor with scale errors and a
# bias (calibration: S = diag(1/1.02, 1/0.98, 1/1.01), b = (0.03, -0.02, 0.05) g) lying 3 deg
# off +Z up for 3 s at 100 Hz with 2 mg noise (deterministic awk generator).
# Usage: run_example.sh MONITOR_AND_APPLY WORK_DIR. Prints "N passed, M failed".
set -u
exe="$1"
work="$2"
rm -rf "$work" && mkdir -p "$work"
pass=0
fail=0
check() {  # check DESCRIPTION COMMAND...
  local d="$1"
  shift
  if "$@"; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL: $d"; fi
}

cat > "$work/cal.json" <<JSON
{"format": "imucal-calibration", "version": 1,
 "accelerometer": {"matrix": [[0.98039215686274506, 0, 0], [0, 1.0204081632653061, 0], [0, 0, 0.99009900990099009]],
                   "bias": [0.03, -0.02, 0.05], "gravity": 1.0, "method": "example"}}
JSON
awk 'BEGIN {
  srand(7); pi = 3.14159265358979; e = 3 * pi / 180; print "t,ax,ay,az";
  for (i = 0; i < 300; ++i) {
    u[1] = 0; u[2] = sin(e); u[3] = cos(e);
    for (k = 1; k <= 3; ++k) { s = 0; for (j = 0; j < 12; ++j) s += rand(); n[k] = 0.002 * (s - 6) }
    printf "%.2f,%.9f,%.9f,%.9f\n", i / 100, 1.02 * u[1] + 0.03 + n[1], 0.98 * u[2] - 0.02 + n[2], 1.01 * u[3] + 0.05 + n[3]
  } }' > "$work/rec.csv"

"$exe" "$work/cal.json" "$work/rec.csv" +z 5 "$work/out.csv" > "$work/ok.log" 2>&1
check "+z within 5 deg exits 0" [ $? -eq 0 ]
check "final feedback still, within tolerance" grep -q "^final: .*still .* within tolerance" "$work/ok.log"
check "angle near 3 deg" grep -Eq "^final: .* (2\.[89][0-9]|3\.[01][0-9]) deg from required" "$work/ok.log"
check "calibrated magnitude 1 g" grep -Eq "mean \|a\| = (0\.99[89]|1\.00[0-2])" "$work/ok.log"
check "calibrated CSV written" [ "$(wc -l < "$work/out.csv")" -eq 301 ]

"$exe" "$work/cal.json" "$work/rec.csv" +x 5 > "$work/x.log" 2>&1
check "+x required exits 3" [ $? -eq 3 ]
check "+x: out of tolerance with a correction" grep -q "OUT OF TOLERANCE  tilt about" "$work/x.log"

"$exe" "$work/missing.json" "$work/rec.csv" > "$work/missing.log" 2>&1
check "missing calibration exits 1" [ $? -eq 1 ]
check "missing calibration named" grep -q "missing.json" "$work/missing.log"

printf 't,ax,ay,az\n0,1,2,x\n' > "$work/bad.csv"
"$exe" "$work/cal.json" "$work/bad.csv" > "$work/bad.log" 2>&1
check "garbled recording exits 1" [ $? -eq 1 ]
check "garbled recording names line 2" grep -q "bad.csv:2: column 4" "$work/bad.log"

[ "$fail" -eq 0 ] || cat "$work/ok.log" "$work/x.log"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
