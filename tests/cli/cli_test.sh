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
grep -Eq "^  six-position \(recommended\) +\+-X \+-Y \+-Z +[0-9.]+ +[0-9.]+" out.txt \
  && grep -Eq "^  gram-schmidt \(reference\) +\+X \+Y \+Z" out.txt \
  && ok "demo prints the recommended method next to the reference one" \
  || bad "demo prints the recommended method next to the reference one"
expect "demo --json has the comparison" 0 '"recommended_method": "six-position"' -- \
  "$IMUCAL" demo --output demo-json.json --json
# The recommended method must beat the reference one on the held-out directions (by 10x here).
"$IMUCAL" demo --output demo-json.json --json >demo.json 2>/dev/null
python3 - demo.json <<'PY' && ok "demo: six-position beats gram-schmidt on the held-out directions" \
  || bad "demo: six-position beats gram-schmidt on the held-out directions"
import json, sys
rows = {r["method"]: r for r in json.load(open(sys.argv[1]))["comparison"]}
gs, six = rows["gram-schmidt"], rows["six-position"]
sys.exit(0 if six["residual_rms_mg"] * 10 < gs["residual_rms_mg"] and
         six["bias_error_mg"] * 10 < gs["bias_error_mg"] else 1)
PY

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

# --- recordings and readers (issue 14 items 10, 14, 15, 20, 21)
# A magnetometer-only log, no time column: points on an ellipsoid, the directions of a
# simulated hand-held session (`imucal simulate`) scaled and offset by awk.
"$IMUCAL" simulate --procedure multi-position --sensor ideal --poses 41 -o mp_ideal.csv > /dev/null \
  || { bad "simulate the magnetometer directions"; }
awk -F, -v OFS=, 'NR == 1 { print "mx,my,mz"; next } NR % 20 == 0 {
  printf "%.4f,%.4f,%.4f\n", 40 * 1.1 * $2 + 12, 40 * 0.9 * $3 - 7, 40 * $4 + 3 }' mp_ideal.csv > magonly.csv
awk 'BEGIN { print "t,mx,my,mz"; for (i = 0; i < 200; ++i) printf "%.3f,%.3f,%.3f,%.3f\n", i * 0.01, 20 + 0.01 * i, -5.0, 40.0 }' > magonly_t.csv
expect "ellipsoid --channel mag on a magnetometer-only log without time or --rate" 0 "saved magnetometer calibration to mag.json" -- \
  "$IMUCAL" calibrate --method ellipsoid --channel mag --input magonly.csv --output mag.json
expect "stats of a magnetometer-only log" 0 "channels: mag" -- "$IMUCAL" stats --input magonly_t.csv
grep -q "magnetometer (n = 200)" out.txt && ! grep -q "accelerometer" out.txt \
  && ok "stats shows the magnetometer block only" || bad "stats shows the magnetometer block only"
expect "check-pose on a magnetometer-only log says it needs the accelerometer" 1 \
  "--input magonly_t.csv has no accelerometer columns \(ax, ay, az\); this command needs them" -- \
  "$IMUCAL" check-pose --input magonly_t.csv
expect "gram-schmidt on a magnetometer-only log says it needs the accelerometer" 1 \
  "has no accelerometer columns" -- "$IMUCAL" calibrate --input magonly_t.csv
expect "ellipsoid --channel accel on a magnetometer-only log" 1 "has no accelerometer columns" -- \
  "$IMUCAL" calibrate --method ellipsoid --input magonly.csv
expect "no time column and no --rate names --rate" 1 "no sample rate given \(--rate HZ\)" -- \
  "$IMUCAL" stats --input magonly.csv
grep -q "CsvReadOptions" out.txt && bad "no C++ names in the --rate message" || ok "no C++ names in the --rate message"

# Lines are capped: /dev/zero through a FIFO (the old whole-file reader took it
# all into memory) and through standard input (the old stream reader grew its
# line buffer without end), under a 300 MB address-space limit.
# (A sanitizer build reserves terabytes of shadow memory: no address-space limit there.)
LIMIT="ulimit -v 300000;"
[ -n "${IMUCAL_SANITIZED:-}" ] && LIMIT=""
rm -f zero.fifo && mkfifo zero.fifo
(head -c 1000000000 /dev/zero > zero.fifo &) 2>/dev/null
expect "stats on 1 GB of zero bytes stops at the line cap (bounded memory)" 1 \
  "zero.fifo:1:1: line 1 is longer than 1048576 bytes" -- \
  bash -c "$LIMIT exec \"$IMUCAL\" stats --input zero.fifo"
rm -f zero.fifo
expect "apply on 1 GB of zero bytes from stdin stops at the line cap" 1 \
  "<stdin>:1:1: line 1 is longer than 1048576 bytes" -- \
  bash -c "$LIMIT head -c 1000000000 /dev/zero | \"$IMUCAL\" apply --input - --calibration cal.json --output zero_out.csv"
expect "calibrate on zero bytes from stdin stops at the line cap" 1 "longer than 1048576 bytes" -- \
  bash -c "$LIMIT head -c 1000000000 /dev/zero | \"$IMUCAL\" calibrate --input -"

# stats streams: the same numbers from a pipe as from the file, and as block_stats gave.
"$IMUCAL" stats --input demo.csv --json > stats_file.json 2>&1
expect "stats --input - reads standard input" 0 '"samples"' -- \
  bash -c "\"$IMUCAL\" stats --input - --json < demo.csv"
cmp -s out.txt stats_file.json || python3 - out.txt stats_file.json <<'PY' && ok "stats from a pipe equals stats of the file" || bad "stats from a pipe equals stats of the file"
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
a.pop("input"); b.pop("input")
sys.exit(0 if a == b else 1)
PY
expect "check-pose --input - reads standard input" 3 "nearest pose" -- \
  bash -c "\"$IMUCAL\" check-pose --input - --target -z < demo.csv"
expect "stats --segments streams and checks the range" 1 "range 2990:3001 is past the 3000 samples" -- \
  "$IMUCAL" stats --input demo.csv --segments 0:10,2990:3001

# Overflow is an error naming the sample, not a NaN mean.
printf 't,ax,ay,az\n0,1,0,0\n1,1e308,0,0\n2,-1e308,0,0\n' > huge.csv
expect "stats of +-1e308 samples is an overflow error naming the sample" 1 "sample 1: accelerometer.*overflows" -- \
  "$IMUCAL" stats --input huge.csv
grep -qi "nan" out.txt && bad "no NaN in the overflow message" || ok "no NaN in the overflow message"

# Old Mac line ends, binary and huge fields in messages.
printf 't,ax,ay,az\r0,0,0,1\r0.01,0,0,1\r0.02,0,0,1\r' > mac.csv
expect "CR-only line ends are read" 0 "samples: 3 " -- "$IMUCAL" stats --input mac.csv
printf 't,ax,ay,az\n0,0,0,1\n0.01,0,\001\033[2J,1\n' > binary.csv
expect "binary bytes in a message are escaped" 1 'non-numeric value "\\x01\\x1b\[2J"' -- \
  "$IMUCAL" stats --input binary.csv
LC_ALL=C grep -q "$(printf '\033')" out.txt && bad "no raw escape byte on the terminal" || ok "no raw escape byte on the terminal"
{ printf 't,ax,ay,az\n0,0,0,1\n0.01,0,'; head -c 1000000 /dev/zero | tr '\0' x; printf ',1\n'; } > bigfield.csv
expect "a 1 MB field is cut in the message" 1 "bigfield.csv:3:3: non-numeric value \"x{40}…\"" -- \
  "$IMUCAL" stats --input bigfield.csv
[ "$(wc -c < out.txt)" -lt 400 ] && ok "the message of a 1 MB field is short" || bad "the message of a 1 MB field is short"

# Time units: ms under a column called t is warned of; --time-scale and names fix it.
awk 'BEGIN { print "t,ax,ay,az"; for (i = 0; i < 300; ++i) printf "%d,0,0,1\n", i * 10 }' > ms_as_t.csv
expect "milliseconds under 't' are warned of and --time-scale is named" 0 \
  "warning: .*gives a sample rate of 0.1 Hz.*--time-scale" -- "$IMUCAL" stats --input ms_as_t.csv
expect "--time-scale ms reads them at 100 Hz without a warning" 0 "sample rate: 100(\.0+)? Hz" -- \
  "$IMUCAL" stats --input ms_as_t.csv --time-scale ms
grep -q "warning" out.txt && bad "no warning with --time-scale ms" || ok "no warning with --time-scale ms"
sed '1s/^t,/t_ms,/' ms_as_t.csv > t_ms.csv
expect "a t_ms column is read as milliseconds" 0 "sample rate: 100(\.0+)? Hz" -- "$IMUCAL" stats --input t_ms.csv
awk 'BEGIN { print "timestamp,ax,ay,az"; for (i = 0; i < 300; ++i) printf "1765%015.0f,0,0,1\n", i * 10000000 }' > epoch_ns.csv
expect "nanosecond epoch stamps are read as ns" 0 "sample rate: 100(\.0+)? Hz" -- "$IMUCAL" stats --input epoch_ns.csv
"$IMUCAL" stats --input t_ms.csv --time-scale minutes > out.txt 2>&1
rc=$?  # a usage error: CLI11's 105, or 2 once usage errors exit 2
{ [ "$rc" -eq 105 ] || [ "$rc" -eq 2 ]; } && grep -q -- "--time-scale" out.txt \
  && ok "--time-scale takes only s, ms, us, ns, auto" || bad "--time-scale takes only s, ms, us, ns, auto (exit $rc)"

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
