#!/usr/bin/env bash
# End-to-end checks of `imucal placement` with examples/placement/lower_body.json
# and recordings of the simulator (`imucal simulate`): every
# sensor placed right, then one sensor misplaced by a known angle, a joint off
# while its sensors are each within tolerance, a missing sensor, an unknown
# name and a sensor that never rests.
# Usage: placement_test.sh /path/to/imucal WORKDIR /path/to/lower_body.json
set -u
IMUCAL="$1"
WORK="$2"
MODEL="$3"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# check NAME -- command args...: passes when the command exits 0
check() {
  local name="$1"
  shift 2
  if "$@" >> out.txt 2>&1; then ok "$name"; else bad "$name"; fi
}

# The recordings come from the project's simulator (`imucal simulate --procedure
# sequence --sensor ideal`: accelerometer in g, gyroscope in deg/s, 2 mg of
# noise per sample, no calibration error, 100 Hz), so every angle is known.
# dir UX,UY,UZ [AXIS DEG]: the direction (UX, UY, UZ), normalised, rotated by
# DEG about the sensor axis AXIS (x, y or z): the up the sensor reads when still.
dir() {
  awk -v u="$1" -v ax="${2:-x}" -v d="${3:-0}" 'BEGIN {
    split(u, v, ","); n = sqrt(v[1] ^ 2 + v[2] ^ 2 + v[3] ^ 2); x = v[1] / n; y = v[2] / n; z = v[3] / n
    a = d * atan2(0, -1) / 180; c = cos(a); s = sin(a)
    if (ax == "x") { X = x; Y = c * y - s * z; Z = s * y + c * z }
    else if (ax == "y") { X = c * x + s * z; Y = y; Z = -s * x + c * z }
    else { X = c * x - s * y; Y = s * x + c * y; Z = z }
    printf "%.9f,%.9f,%.9f", X, Y, Z }'
}
# sim FILE --pose UP:STILL_S[:MOVE_S]...
sim() {
  local out="$1"
  shift
  "$IMUCAL" simulate --procedure sequence --sensor ideal -o "$out" "$@" > /dev/null || exit 1
}
PELVIS=0.966,0,-0.259
LIMB=1,0,0
FOOT=-0.342,0,0.940
# All placed right.
sim pelvis.csv --pose "$(dir $PELVIS)":3
sim thigh_l.csv --pose "$(dir $LIMB)":3
sim shank_l.csv --pose "$(dir $LIMB y 3)":3
sim foot_l.csv --pose "$(dir $FOOT)":3
sim thigh_r.csv --pose "$(dir $LIMB y -2)":3
sim shank_r.csv --pose "$(dir $LIMB)":3
sim foot_r.csv --pose "$(dir $FOOT)":3
# thigh_l: right at first, then moved (1 s) and left 15 deg off about its z axis.
sim thigh_l_bad.csv --pose "$(dir $LIMB)":2:1 --pose "$(dir $LIMB z 15)":3
# thigh_r +6 deg and shank_r -6 deg about z: each within tolerance, the knee 12 deg bent.
sim thigh_r_6.csv --pose "$(dir $LIMB z 6)":3
sim shank_r_6.csv --pose "$(dir $LIMB z -6)":3
sim wrist.csv --pose +z:3
# never at rest: three moves of 1 s each
sim shank_l_moving.csv --pose +z:0:1 --pose +x:0:1 --pose -z:0:1 --pose +y:0

ALL_OK=(--input pelvis=pelvis.csv --input thigh_l=thigh_l.csv --input shank_l=shank_l.csv
        --input foot_l=foot_l.csv --input thigh_r=thigh_r.csv --input shank_r=shank_r.csv
        --input foot_r=foot_r.csv)

# --- every sensor placed right: PASS
expect "all seven sensors placed right: PASS (exit 0)" 0 "^PASS: 7 of 7 sensors ok, 6 of 6 joints ok" -- \
  "$IMUCAL" placement --model "$MODEL" "${ALL_OK[@]}"
grep -Eq "thigh_l +thigh_l.csv: 300 samples, last still window ends at t 2.99 s" out.txt \
  && ok "the report names each recording and its still window" \
  || bad "the report names each recording and its still window"
grep -Eq "shank_l: ok, (2\.9[5-9]|3\.0[0-5]) deg from the required up \(tolerance 8\.00 deg\)" out.txt \
  && ok "a sensor 3 deg off within 8 deg is ok, with its angle" \
  || bad "a sensor 3 deg off within 8 deg is ok, with its angle"
grep -Eq "ankle_l \(shank_l-foot_l\): ok, 11[23]\.[0-9]+ deg" out.txt \
  && ok "the ankle's relative inclination is about 113 deg (shank 3 deg back)" \
  || bad "the ankle's relative inclination is about 113 deg (shank 3 deg back)"

# --- one sensor misplaced, one joint off, one missing, one unknown
BAD=(--input pelvis=pelvis.csv --input thigh_l=thigh_l_bad.csv --input shank_l=shank_l.csv
     --input foot_l=foot_l.csv --input thigh_r=thigh_r_6.csv --input shank_r=shank_r_6.csv
     --input wrist=wrist.csv)
expect "misplaced, bent, missing and unknown: FAIL (exit 3)" 3 "^FAIL: 5 of 7 sensors ok" -- \
  "$IMUCAL" placement --model "$MODEL" "${BAD[@]}"
grep -Eq "thigh_l: out of tolerance, 1(4\.9[5-9]|5\.0[0-5]) deg from the required up \(tolerance 10\.00 deg\); correction: tilt about -z \(turn the sensor about its \+z axis \(right-hand rule\)\)" out.txt \
  && ok "thigh_l: 15 deg off, corrected about its +z axis (its last still window)" \
  || bad "thigh_l: 15 deg off, corrected about its +z axis (its last still window)"
grep -Eq "thigh_r: ok, (5\.9[5-9]|6\.0[0-5]) deg" out.txt && grep -Eq "shank_r: ok, (5\.9[5-9]|6\.0[0-5]) deg" out.txt \
  && ok "thigh_r and shank_r are each within tolerance" || bad "thigh_r and shank_r are each within tolerance"
grep -Eq "knee_r \(thigh_r-shank_r\): out of tolerance, 1(1\.9[5-9]|2\.0[0-5]) deg \(expected 0\.00 \+/- 5\.00 deg\)" out.txt \
  && ok "knee_r: 12 deg relative inclination, out of 0 +/- 5 deg" \
  || bad "knee_r: 12 deg relative inclination, out of 0 +/- 5 deg"
grep -q "foot_r: missing (no reading)" out.txt && grep -q "missing sensors (no reading): foot_r" out.txt \
  && ok "foot_r is reported missing" || bad "foot_r is reported missing"
grep -q "ankle_r (shank_r-foot_r): not checked: foot_r is missing" out.txt \
  && ok "the joint of the missing sensor is not checked" || bad "the joint of the missing sensor is not checked"
grep -q "unknown sensors (not in the model): wrist" out.txt \
  && ok "the unknown name is listed" || bad "the unknown name is listed"

expect "--json report" 3 '"pass": false' -- "$IMUCAL" placement --model "$MODEL" "${BAD[@]}" --json
check "the JSON report holds every verdict and number" -- python3 - out.txt <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
s = {x["name"]: x for x in r["sensors"]}
j = {x["name"]: x for x in r["joints"]}
assert r["pass"] is False
assert len(s) == 7 and len(j) == 6
t = s["thigh_l"]
assert t["status"] == "out of tolerance" and not t["pass"], t
assert abs(t["error_deg"] - 15.0) < 0.05, t
assert t["correction"]["axis_words"] == "tilt about -z", t
assert abs(t["correction"]["axis"][2] + 1) < 1e-3, t
assert t["input"] == "thigh_l_bad.csv" and t["samples"] == 600, t
assert abs(t["still_window_t_s"] - 5.99) < 1e-6, t
assert s["foot_r"]["status"] == "missing" and s["foot_r"]["error_deg"] is None
assert s["pelvis"]["status"] == "ok" and s["pelvis"]["error_deg"] < 0.1
k = j["knee_r"]
assert k["status"] == "out of tolerance" and abs(k["inclination_deg"] - 12.0) < 0.05, k
assert abs(k["error_deg"] - 12.0) < 0.05 and k["expected_deg"] == 0, k
assert j["ankle_r"]["status"] == "not checked" and j["ankle_r"]["inclination_deg"] is None
assert j["knee_l"]["status"] == "out of tolerance"  # the misplaced thigh bends it
assert r["missing_sensors"] == ["foot_r"] and r["unknown_sensors"] == ["wrist"], r
assert r["moving_sensors"] == [] and r["invalid_sensors"] == []
PY

# --- an unknown name alone fails, unless allowed
expect "an unknown name fails the check" 3 "^FAIL: 7 of 7 sensors ok, 6 of 6 joints ok" -- \
  "$IMUCAL" placement --model "$MODEL" "${ALL_OK[@]}" --input wrist=wrist.csv
expect "--allow-unknown reports it but passes" 0 "^PASS: .*|unknown sensors \(not in the model\): wrist" -- \
  "$IMUCAL" placement --model "$MODEL" "${ALL_OK[@]}" --input wrist=wrist.csv --allow-unknown
grep -q "unknown sensors (not in the model): wrist" out.txt \
  && ok "--allow-unknown still lists the unknown name" || bad "--allow-unknown still lists the unknown name"

# --- a sensor that never rests
expect "a sensor that never rests is moving: FAIL" 3 "moving sensors: shank_l" -- \
  "$IMUCAL" placement --model "$MODEL" --input pelvis=pelvis.csv --input thigh_l=thigh_l.csv \
  --input shank_l=shank_l_moving.csv --input foot_l=foot_l.csv --input thigh_r=thigh_r.csv \
  --input shank_r=shank_r.csv --input foot_r=foot_r.csv
grep -q "shank_l_moving.csv: 300 samples, never still" out.txt \
  && ok "the moving recording is named as never still" || bad "the moving recording is named as never still"
grep -q "knee_l (thigh_l-shank_l): not checked: shank_l is moving" out.txt \
  && ok "its joints are not checked" || bad "its joints are not checked"

# --- per-sensor calibration
# thigh_l read through a bias of (0, 0.2, 0) g: raw data 11 deg off, calibrated right.
awk -F, -v OFS=, -v CONVFMT=%.17g 'NR > 1 { $3 += 0.2 } 1' thigh_l.csv > thigh_l_biased.csv
cat > thigh_cal.json <<'JS'
{"format": "imucal-calibration", "version": 1,
 "accelerometer": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0, 0.2, 0],
                   "gravity": 1.0, "method": "test"}}
JS
BIASED=(--input pelvis=pelvis.csv --input thigh_l=thigh_l_biased.csv --input shank_l=shank_l.csv
        --input foot_l=foot_l.csv --input thigh_r=thigh_r.csv --input shank_r=shank_r.csv
        --input foot_r=foot_r.csv)
expect "a biased sensor without its calibration is out of tolerance" 3 "thigh_l: out of tolerance, 11\.[0-9]+ deg" -- \
  "$IMUCAL" placement --model "$MODEL" "${BIASED[@]}"
expect "--calibration NAME=file applies it to that sensor: PASS" 0 "^PASS" -- \
  "$IMUCAL" placement --model "$MODEL" "${BIASED[@]}" --calibration thigh_l=thigh_cal.json
grep -q "calibrated by thigh_cal.json" out.txt && ok "the report names the calibration" \
  || bad "the report names the calibration"

# --- errors
expect "--input without NAME= is refused" 1 "--input: expected NAME=FILE, got 'pelvis.csv'" -- \
  "$IMUCAL" placement --model "$MODEL" --input pelvis.csv
expect "a sensor given twice is refused" 1 "sensor 'pelvis' is given twice" -- \
  "$IMUCAL" placement --model "$MODEL" --input pelvis=pelvis.csv --input pelvis=foot_l.csv
expect "a calibration for a sensor without input is refused" 1 "sensor 'foot_r' has no --input" -- \
  "$IMUCAL" placement --model "$MODEL" --input pelvis=pelvis.csv --calibration foot_r=thigh_cal.json
expect "a missing recording names the sensor and the file" 1 "sensor 'pelvis': .*nope.csv" -- \
  "$IMUCAL" placement --model "$MODEL" --input pelvis=nope.csv
printf '{"format": "imucal-placement", "version": 1, "sensors": {"a": {"up": [0, 0, 0], "tolerance_deg": 5}}}\n' > bad_model.json
expect "a bad model is refused with its position" 1 "bad_model.json:1:[0-9]+: sensors.a.up" -- \
  "$IMUCAL" placement --model bad_model.json --input a=pelvis.csv

cli_test_finish
