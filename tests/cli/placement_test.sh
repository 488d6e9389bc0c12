#!/usr/bin/env bash
# End-to-end checks of `imucal placement` with examples/placement/lower_body.json
# and recordings generated here (python3, standard library only): every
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

# check NAME -- python3 script args...: passes when the script exits 0
check() {
  local name="$1"
  shift 2
  if "$@" >> out.txt 2>&1; then ok "$name"; else bad "$name"; fi
}

# gen.py FILE PHASE...   PHASE = still:SECONDS:UX,UY,UZ[:AXIS:DEG] or move:SECONDS
# A still phase reads gravity-up along (UX, UY, UZ) (normalised), rotated by
# DEG about the sensor axis AXIS (x, y or z), 1 mg noise; a move phase swings
# the sensor (0.3 g, 60 deg/s). 100 Hz, columns t,ax,ay,az,gx,gy,gz in g, deg/s.
cat > gen.py <<'PY'
import math, random, sys
path = sys.argv[1]
rnd = random.Random(sum(path.encode()))
rows, t = [], 0.0
def rot(v, axis, deg):
    a = math.radians(deg); c, s = math.cos(a), math.sin(a)
    x, y, z = v
    if axis == "x": return [x, c * y - s * z, s * y + c * z]
    if axis == "y": return [c * x + s * z, y, -s * x + c * z]
    return [c * x - s * y, s * x + c * y, z]
for phase in sys.argv[2:]:
    p = phase.split(":")
    n = int(round(float(p[1]) * 100))
    if p[0] == "still":
        u = [float(v) for v in p[2].split(",")]
        norm = math.sqrt(sum(v * v for v in u)); u = [v / norm for v in u]
        if len(p) > 3: u = rot(u, p[3], float(p[4]))
    for i in range(n):
        if p[0] == "still":
            acc, gyr = list(u), [0.0, 0.0, 0.0]
        else:
            w = math.sin(2 * math.pi * 1.5 * i / 100)
            acc, gyr = [0.3 * w, 0.2 * w, 1.0 - 0.1 * w], [60 * w, -40 * w, 10 * w]
        acc = [v + rnd.gauss(0, 0.001) for v in acc]
        gyr = [v + rnd.gauss(0, 0.05) for v in gyr]
        rows.append((t, acc, gyr)); t += 0.01
with open(path, "w") as f:
    f.write("t,ax,ay,az,gx,gy,gz\n")
    for t, a, g in rows:
        f.write("%.3f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f\n" % (t, a[0], a[1], a[2], g[0], g[1], g[2]))
PY
PELVIS=0.966,0,-0.259
LIMB=1,0,0
FOOT=-0.342,0,0.940
gen() { python3 gen.py "$@" || exit 1; }
# All placed right.
gen pelvis.csv still:3:$PELVIS
gen thigh_l.csv still:3:$LIMB
gen shank_l.csv still:3:$LIMB:y:3
gen foot_l.csv still:3:$FOOT
gen thigh_r.csv still:3:$LIMB:y:-2
gen shank_r.csv still:3:$LIMB
gen foot_r.csv still:3:$FOOT
# thigh_l: right at first, then moved and left 15 deg off about its z axis.
gen thigh_l_bad.csv still:2:$LIMB move:1 still:3:$LIMB:z:15
# thigh_r +6 deg and shank_r -6 deg about z: each within tolerance, the knee 12 deg bent.
gen thigh_r_6.csv still:3:$LIMB:z:6
gen shank_r_6.csv still:3:$LIMB:z:-6
gen wrist.csv still:3:0,0,1
gen shank_l_moving.csv move:3

ALL_OK=(--input pelvis=pelvis.csv --input thigh_l=thigh_l.csv --input shank_l=shank_l.csv
        --input foot_l=foot_l.csv --input thigh_r=thigh_r.csv --input shank_r=shank_r.csv
        --input foot_r=foot_r.csv)

# --- every sensor placed right: PASS
expect "all seven sensors placed right: PASS (exit 0)" 0 "^PASS: 7 of 7 sensors ok, 6 of 6 joints ok" -- \
  "$IMUCAL" placement --model "$MODEL" "${ALL_OK[@]}"
grep -Eq "thigh_l +thigh_l.csv: 300 samples, last still window ends at t 2.99 s" out.txt \
  && ok "the report names each recording and its still window" \
  || bad "the report names each recording and its still window"
grep -Eq "shank_l: ok, 3\.0[0-9] deg from the required up \(tolerance 8\.00 deg\)" out.txt \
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
grep -Eq "thigh_r: ok, 6\.0[0-9] deg" out.txt && grep -Eq "shank_r: ok, (5\.9[5-9]|6\.0[0-5]) deg" out.txt \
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
python3 - <<'PY' || exit 1
# thigh_l read through a bias of (0, 0.2, 0) g: raw data 11 deg off, calibrated right.
rows = open("thigh_l.csv").read().splitlines()
out = [rows[0]]
for r in rows[1:]:
    v = r.split(","); v[2] = "%.6f" % (float(v[2]) + 0.2); out.append(",".join(v))
open("thigh_l_biased.csv", "w").write("\n".join(out) + "\n")
PY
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
