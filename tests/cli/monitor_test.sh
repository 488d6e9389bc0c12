#!/usr/bin/env bash
# End-to-end checks of `imucal monitor` on recordings of the simulator
# (`imucal simulate`): a still sensor tilted by a known angle, moving
# phases, a calibration to apply, pacing of the replay.
# Usage: monitor_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# check NAME -- command args...: passes when the command exits 0
check() {
  local name="$1"
  shift 2
  if "$@" >> out.txt 2>&1; then ok "$name"; else bad "$name"; fi
}

# The recordings come from the project's simulator (`imucal simulate --procedure
# sequence --sensor ideal`: accelerometer in g, gyroscope in deg/s, 2 mg and
# 0.05 deg/s of noise per sample, no calibration error), so every tilt below is
# known exactly. up DEG: the housing direction that points up when the sensor
# lies with its +x end raised by DEG from flat, (sin a, 0, cos a).
up() { awk -v d="$1" 'BEGIN { a = d * atan2(0, -1) / 180; printf "%.9f,0,%.9f", sin(a), cos(a) }'; }
# sim FILE --pose UP:STILL_S[:MOVE_S]...: a move to +x and back makes a moving phase
sim() {
  local out="$1"
  shift
  "$IMUCAL" simulate --procedure sequence --sensor ideal -o "$out" "$@" > /dev/null || exit 1
}
sim tilt.csv --pose "$(up 5)":3:1 --pose +x:0:1 --pose "$(up 5)":3
sim flat_end.csv --pose "$(up 5)":3:1 --pose +x:0:1 --pose "$(up 0.5)":3
sim ends_moving.csv --pose "$(up 1)":3:1 --pose +x:0:1 --pose -z:0
sim moving.csv --pose +z:0:1 --pose +x:0:1 --pose -z:0:1 --pose +y:0:1 --pose +z:0
sim short.csv --pose +z:2
# 0.05 g of bias on ax (awk: the simulator's sensor has none)
awk -F, -v OFS=, -v CONVFMT=%.17g 'NR > 1 { $2 += 0.05 } 1' tilt.csv | head -301 > biased.csv
cat > cal.json <<'JS'
{"format": "imucal-calibration", "version": 1,
 "accelerometer": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0.05, 0, 0],
                   "gravity": 1.0, "method": "test"}}
JS

# --- a still sensor 5 deg off the target: angle, correction words, exit 3
expect "5 deg tilt is out of a 2 deg tolerance (exit 3)" 3 "OUT OF TOLERANCE" -- \
  "$IMUCAL" monitor --input tilt.csv --target +z --as-fast-as-possible
grep -Eq "final still window .*: (4\.9[5-9]|5\.0[0-5]) deg from the target" out.txt \
  && ok "summary reports the 5.0 deg tilt" || bad "summary reports the 5.0 deg tilt"
grep -Eq "correction: (4\.9[5-9]|5\.0[0-5]) deg off: tilt about -y \(turn the sensor about its \+y axis \(right-hand rule\)\)" out.txt \
  && ok "correction names tilt about -y / turn about +y" || bad "correction names tilt about -y / turn about +y"
grep -Eq "^t +[0-9.]+ s +STILL" out.txt && grep -Eq "^t +[0-9.]+ s +MOVING" out.txt \
  && ok "plain lines show STILL and MOVING" || bad "plain lines show STILL and MOVING"
grep -q $'\x1b' out.txt && bad "no escape sequences when stdout is not a terminal" \
  || ok "no escape sequences when stdout is not a terminal"
grep -Eq "summary: 800 samples" out.txt && ok "summary counts the samples" || bad "summary counts the samples"
expect "the same recording within a 6 deg tolerance (exit 0)" 0 "OK" -- \
  "$IMUCAL" monitor --input tilt.csv --target +z --tolerance-deg 6 --as-fast-as-possible
expect "verdict uses the final still window (0.5 deg, exit 0)" 0 "final still window .*: 0\.[45][0-9] deg" -- \
  "$IMUCAL" monitor --input flat_end.csv --as-fast-as-possible
expect "a recording ending in motion uses its last still window (1 deg)" 0 "final still window \(t 3\.0[0-9] s.*: (1\.0|0\.9)[0-9] deg" -- \
  "$IMUCAL" monitor --input ends_moving.csv --as-fast-as-possible
expect "never still: no verdict, exit 3" 3 "never still" -- \
  "$IMUCAL" monitor --input moving.csv --as-fast-as-possible
expect "--target-vector along the tilt reads 0 deg" 0 "final still window .*: 0\.[0-9]+ deg" -- \
  "$IMUCAL" monitor --input tilt.csv --target-vector 0.0871557,0,0.9961947 --tolerance-deg 0.2 \
  --as-fast-as-possible
expect "another axis: +x target is 85 deg away" 3 ": (84\.9[5-9]|85\.0[0-5]) deg from the target" -- \
  "$IMUCAL" monitor --input tilt.csv --target +x --as-fast-as-possible

# --- the calibration's accelerometer block is applied
expect "raw biased data reads about 7.9 deg" 3 ": 7\.[89][0-9] deg from the target" -- \
  "$IMUCAL" monitor --input biased.csv --as-fast-as-possible
expect "with --calibration the bias is removed (5.0 deg)" 3 ": (4\.9[5-9]|5\.0[0-5]) deg from the target" -- \
  "$IMUCAL" monitor --input biased.csv --calibration cal.json --as-fast-as-possible

# --- JSON: one object per update, every line parses, changes are reported
expect "--json runs" 3 '"event":"summary"' -- \
  "$IMUCAL" monitor --input tilt.csv --json --as-fast-as-possible --every-s 0.5
check "every --json line parses; fields and values are right" -- python3 - out.txt <<'PY'
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
ups = [l for l in lines if l["event"] in ("update", "change")]
summ = lines[-1]
assert summ["event"] == "summary" and summ["samples"] == 800, summ
assert summ["verdict"] == "out of tolerance" and summ["within_tolerance"] is False, summ
fin = summ["final_still"]
assert abs(fin["angle_deg"] - 5.0) < 0.05, fin
assert fin["correction"]["axis_words"] == "tilt about -y", fin
assert "its +y axis" in fin["correction"]["body_words"], fin
assert abs(fin["correction"]["axis"][1] + 1) < 1e-3, fin
assert fin["nearest_pose"] == "+Z up", fin
assert abs(fin["axis_to_vertical_deg"][2] - 5.0) < 0.05, fin
assert abs(fin["magnitude_error"]) < 0.01, fin
keys = {"t_s", "still", "still_for_s", "up", "nearest_pose", "angle_deg", "within_tolerance",
        "correction", "axis_to_vertical_deg", "magnitude_error", "spikes", "saturated"}
for u in ups:
    assert keys <= set(u), set(u) ^ keys
# updates every 0.5 s of recording time plus the state changes
assert 16 <= len(ups) <= 40, len(ups)
stills = [u["still"] for u in ups]
assert True in stills and False in stills
changes = [u for u in ups if u["event"] == "change"]
assert any(c["still"] for c in changes) and any(not c["still"] for c in changes), changes
# within a still phase the tilt reads 5 deg
assert all(abs(u["angle_deg"] - 5.0) < 0.1 for u in ups if u["still"] and u["still_for_s"] > 0.5)
PY
expect "--json with a tolerance met: verdict within tolerance" 0 '"verdict":"within tolerance"' -- \
  "$IMUCAL" monitor --input tilt.csv --json --as-fast-as-possible --tolerance-deg 6

# --- on a terminal the status block is redrawn in place
if command -v script > /dev/null 2>&1; then
  script -qec "$IMUCAL monitor --input tilt.csv --as-fast-as-possible --every-s 1" /dev/null > out.txt 2>&1
  if grep -q $'\x1b\[4A' out.txt && grep -q "tilt \[" out.txt && grep -q $'\x1b\[2K' out.txt; then
    ok "terminal: the block is redrawn with cursor-up and clear-line"
  else
    bad "terminal: the block is redrawn with cursor-up and clear-line"
  fi
  grep -Eq "correction: (4\.9[5-9]|5\.0[0-5]) deg off: tilt about -y" out.txt && grep -q "STILL for" out.txt \
    && ok "terminal: the block shows the state and the correction hint" \
    || bad "terminal: the block shows the state and the correction hint"
else
  echo "skip terminal checks (no 'script' command)"
fi

# --- pacing: a 2 s recording at --speed 4 takes about 0.5 s
start=$(date +%s.%N)
"$IMUCAL" monitor --input short.csv --speed 4 > out.txt 2>&1
rc=$?
end=$(date +%s.%N)
check "--speed 4 replays 2 s in about 0.5 s (exit $rc)" -- awk -v el="$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')" -v rc=$rc \
  'BEGIN { printf "elapsed %.3f s\n", el; exit !(rc == 0 && el >= 0.45 && el <= 3.0) }'

# --- errors
expect "bad --target is named" 1 "--target: '\+w' is not one of" -- \
  "$IMUCAL" monitor --input tilt.csv --target +w --as-fast-as-possible
expect "zero --target-vector is refused" 1 "--target-vector: '0,0,0' is the zero vector" -- \
  "$IMUCAL" monitor --input tilt.csv --target-vector 0,0,0 --as-fast-as-possible
expect "a missing recording is named" 1 "nope.csv" -- \
  "$IMUCAL" monitor --input nope.csv --as-fast-as-possible
cat > gyro_cal.json <<'JS'
{"format": "imucal-calibration", "version": 1,
 "gyroscope": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0.5, 0, 0], "gravity": 1.0,
               "method": "test"}}
JS
expect "a calibration file without accelerometer block is refused" 1 "'gyro_cal.json' has no accelerometer calibration" -- \
  "$IMUCAL" monitor --input tilt.csv --calibration gyro_cal.json --as-fast-as-possible
"$IMUCAL" monitor --input tilt.csv --speed 2 --as-fast-as-possible > out.txt 2>&1
[ $? -ne 0 ] && ok "--speed and --as-fast-as-possible exclude each other" \
  || bad "--speed and --as-fast-as-possible exclude each other"

# --- issue 14 item 21: a timestamp gap in real-time replay is not slept through
# 1 s of still data, a 1e7 s (115 days) gap, 1 s more. The old replay slept
# the whole gap; `timeout` only guards against that hang.
sim still2.csv --pose +z:2
awk -F, -v OFS=, -v CONVFMT=%.17g 'NR > 101 { $1 += 1e7 } 1' still2.csv > gap.csv
expect "a 1e7 s timestamp gap is capped, with one warning naming it" 0 \
  "warning: --input gap.csv: the timestamps jump by 1e\+07 s before sample 100.*pauses 1 s" -- \
  timeout 60 "$IMUCAL" monitor --input gap.csv --window-s 0.5 --tolerance-deg 5
[ "$(grep -c "jump by" out.txt)" -eq 1 ] && ok "the gap warning is printed once" || bad "the gap warning is printed once"
expect "monitor on a magnetometer-only log says it needs the accelerometer" 1 \
  "has no accelerometer columns \(ax, ay, az\); this command needs them" -- \
  bash -c "printf 't,mx,my,mz\n0,1,2,3\n0.01,1,2,3\n' > magonly.csv; \"$IMUCAL\" monitor --input magonly.csv"

cli_test_finish
