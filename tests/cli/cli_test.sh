#!/usr/bin/env bash
# End-to-end checks of the imucal command-line tool.
# Usage: cli_test.sh /path/to/imucal WORKDIR   (IMUCAL_DATA_DIR enables the real-data checks)
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# --- demo: simulate, calibrate, save, compare
expect "demo runs and saves the calibration" 0 "(saved accelerometer calibration to|updated accelerometer block of) demo-calibration.json" -- \
  "$IMUCAL" demo --recording demo.csv
[ -s demo-calibration.json ] && grep -q '"format": "imucal-calibration"' demo-calibration.json \
  && ok "demo file is an imucal calibration" || bad "demo file is an imucal calibration"
grep -q "recovered vs true" out.txt && ok "demo prints recovered vs true" || bad "demo prints recovered vs true"
grep -q "u_A" out.txt && grep -q "angle between axes" out.txt && ok "demo prints the parameter table" \
  || bad "demo prints the parameter table"

# --- calibrate on the demo's own recording (raw counts)
expect "calibrate gram-schmidt on a recording" 0 "(saved accelerometer calibration to|updated accelerometer block of) cal.json" -- \
  "$IMUCAL" calibrate --method gram-schmidt --input demo.csv --input-gravity 16384 --output cal.json
grep -q "still intervals: 3" out.txt && ok "calibrate reports the 3 intervals" || bad "calibrate reports the 3 intervals"
expect "calibrate --json gives the matrix" 0 '"matrix"' -- \
  "$IMUCAL" calibrate --method gram-schmidt --input demo.csv --input-gravity 16384 --json
expect "calibrate writes the reference CSV" 0 "(saved accelerometer calibration to|updated accelerometer block of) cal.csv" -- \
  "$IMUCAL" calibrate --input demo.csv --input-gravity 16384 --output cal.csv
[ "$(grep -c , cal.csv)" -eq 4 ] && ok "reference CSV has 4 rows" || bad "reference CSV has 4 rows"
expect "calibrate without --input-gravity on counts says what is wrong" 1 "far from the gravity in the input.s units \(--input-gravity\).*near 16384 counts per g" -- \
  "$IMUCAL" calibrate --input demo.csv
expect "calibrate with explicit segments" 0 "saved" -- \
  "$IMUCAL" calibrate --input demo.csv --input-gravity 16384 --segments 100:700,1200:1800,2300:2900 \
  --bias 573,-344,770 --output cal2.json
expect "bad --bias is named" 1 "--bias: expected three" -- \
  "$IMUCAL" calibrate --input demo.csv --input-gravity 16384 --bias 1,2
expect "unknown method is refused" 2 "method" -- \
  "$IMUCAL" calibrate --input demo.csv --method kalman

# --- apply and check the calibrated recording
expect "apply writes a calibrated recording" 0 "applied accelerometer calibration" -- \
  "$IMUCAL" apply --input demo.csv --calibration cal.json --output calibrated.csv
expect "stats of the calibrated +Z pose is near 1 g" 0 '"mean"' -- \
  "$IMUCAL" stats --input calibrated.csv --segments 2300:2900 --json
python3 - out.txt <<'PY' && ok "calibrated +Z pose reads 1 g within 2 mg" || bad "calibrated +Z pose reads 1 g within 2 mg"
import json, sys, math
m = json.load(open(sys.argv[1]))["blocks"][0]["accel"]["mean"]
sys.exit(0 if abs(math.sqrt(sum(v * v for v in m)) - 1.0) < 2e-3 and m[2] > 0.99 else 1)
PY
expect "stats --still finds the poses" 0 "still intervals: 3" -- "$IMUCAL" stats --input calibrated.csv --still

# --- check-pose: the last pose is +Z up
expect "check-pose in tolerance (calibrated, last pose +Z up)" 0 "-> OK" -- \
  "$IMUCAL" check-pose --input calibrated.csv --target +z --tolerance-deg 1
expect "check-pose out of tolerance exits 3" 3 "OUT OF TOLERANCE" -- \
  "$IMUCAL" check-pose --input demo.csv --target -z --tolerance-deg 2
expect "check-pose --json" 3 '"within_tolerance": false' -- \
  "$IMUCAL" check-pose --input demo.csv --target +y --json
expect "check-pose bad target" 1 "not one of" -- "$IMUCAL" check-pose --input demo.csv --target +w

# --- bad input: file, line and column in the message
printf 't,ax,ay,az\n0,0,0,1\n0.01,0,abc,1\n' > bad.csv
expect "non-numeric field names line and column" 1 "bad.csv:3" -- "$IMUCAL" stats --input bad.csv
expect "missing file is named" 1 "nope.csv" -- "$IMUCAL" stats --input nope.csv
printf '{"format":"imucal-calibration","version":1,"accelerometer":{"matrix":[[1,0,0],[0,1,0]],"bias":[0,0,0]}}' > badcal.json
expect "malformed calibration is refused" 1 "badcal.json" -- \
  "$IMUCAL" apply --input demo.csv --calibration badcal.json --output x.csv
[ ! -e x.csv ] && ok "nothing written after a refused calibration" || bad "nothing written after a refused calibration"

# --- real data (skipped without IMUCAL_DATA_DIR)
if [ -n "${IMUCAL_DATA_DIR:-}" ] && [ -d "$IMUCAL_DATA_DIR/mpu6050_static" ]; then
  expect "stats on the MPU-6050 still recording" 0 "samples: 13181" -- \
    "$IMUCAL" stats --input "$IMUCAL_DATA_DIR/mpu6050_static/mpu6050_static_z-pointing-front-and-x-up.csv"
  expect "check-pose on the MPU-6050 recording (x down)" 0 "nearest pose   -X up" -- \
    "$IMUCAL" check-pose --input "$IMUCAL_DATA_DIR/mpu6050_static/mpu6050_static_z-pointing-front-and-x-up.csv" \
    --target -x --tolerance-deg 5
  expect "six-position on the imucal Ferraris session" 0 "Ferraris K" -- \
    "$IMUCAL" calibrate --method six-position --input "$IMUCAL_DATA_DIR/imucal_ferraris/annotated_session.csv" \
    --rate 204.8 --gravity 9.81 --output six.json
  grep -q '"method": "six-position"' six.json && ok "six-position file names its method" \
    || bad "six-position file names its method"
  expect "ellipsoid on the ICM-20948 accelerometer tumble (Magneto settings)" 0 "289 used, 11 rejected" -- \
    "$IMUCAL" calibrate --method ellipsoid --input "$IMUCAL_DATA_DIR/icm20948_magneto/icm_20948_cal_acc.csv" \
    --columns ax,ay,az --rate 5 --target mean --reject-sigma 2
  expect "ellipsoid --json reports the rejected points" 0 '"rejected"' -- \
    "$IMUCAL" calibrate --method ellipsoid --input "$IMUCAL_DATA_DIR/icm20948_magneto/icm_20948_cal_acc.csv" \
    --columns ax,ay,az --rate 5 --target mean --reject-sigma 2 --json
  expect "multi-position on a six-pose session says how many poses it needs" 1 "9" -- \
    "$IMUCAL" calibrate --method multi-position --input "$IMUCAL_DATA_DIR/imucal_ferraris/annotated_session.csv" \
    --rate 204.8 --gravity 9.81
else
  echo "skip real-data checks: IMUCAL_DATA_DIR is not set"
fi

cli_test_finish
