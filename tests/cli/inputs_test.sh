#!/usr/bin/env bash
# Input conveniences (issue 18): the shapes other loggers write, made by
# `imucal simulate` (ROS `rostopic echo -p` and PlotJuggler names in SI units,
# the MPU-6050 sketch's AcX ... GyZ and Tmp, millis / micros / ns time
# columns, a boot banner, a last line cut mid-write), read by every command
# that takes a recording; several --input (multi-position and ellipsoid on
# the union of the files, --output-dir for one calibration per file); and the
# shared real data under IMUCAL_DATA_DIR where a shape applies (copied into
# the work folder only, never into the tree).
# Usage: inputs_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# A number from a --json report: jnum FILE PYTHON-EXPRESSION-ON-d
jnum() { python3 -c "import json,sys; d=json.load(open('$1')); print($2)"; }
# Pass when |a - b| <= tol.
near() {
  local name="$1" a="$2" b="$3" tol="$4"
  if python3 -c "import sys; sys.exit(0 if abs($a - ($b)) <= $tol else 1)"; then ok "$name"
  else echo "     | $a vs $b (tol $tol)" > out.txt; bad "$name"; fi
}

# --- the simulator writes the shapes
expect "simulate: ROS rostopic echo -p of a six-position session" 0 "wrote" -- \
  "$IMUCAL" simulate --procedure six-position --sensor ideal --header ros --seed 2 -o ros_six.csv
expect "ROS header as rostopic writes it" 0 "%time,field.header.seq,field.header.stamp" -- head -1 ros_six.csv
expect "simulate: PlotJuggler multi-position" 0 "wrote" -- \
  "$IMUCAL" simulate --procedure multi-position --sensor ideal --header plotjuggler --seed 3 -o pj_mp.csv
expect "PlotJuggler header" 0 "^__time,/imu/angular_velocity/x" -- head -1 pj_mp.csv
expect "simulate: the MPU-6050 sketch with millis, a banner and a cut last line" 0 "wrote" -- \
  "$IMUCAL" simulate --procedure six-position --header mpu6050-sketch --time-column millis \
  --banner --truncate-last --seed 4 -o sketch_six.csv --truth sketch_truth.json
expect "sketch file starts with the banner" 0 "^Initializing I2C devices" -- head -1 sketch_six.csv
expect "sketch header on line 4" 0 "^millis,AcX,AcY,AcZ,Tmp,GyX,GyY,GyZ" -- sed -n 4p sketch_six.csv
if [ -n "$(tail -c 1 sketch_six.csv)" ]; then ok "the cut file has no final line end"; else bad "the cut file has no final line end"; fi
expect "simulate: ferraris, sketch names, micros" 0 "wrote" -- \
  "$IMUCAL" simulate --procedure ferraris --header mpu6050-sketch --time-column micros --seed 3 -o sketch_fer.csv
expect "simulate: still, ns time column, banner" 0 "wrote" -- \
  "$IMUCAL" simulate --procedure still --sensor ideal --duration-s 300 --time-column ns --banner -o still_ns.csv
expect "simulate: ROS needs the ideal sensor (SI units)" 2 "--header ros writes sensor_msgs/Imu in SI units" -- \
  "$IMUCAL" simulate --procedure still --header ros -o x.csv
expect "simulate: ROS has its own time columns" 2 "leave out --time-column" -- \
  "$IMUCAL" simulate --procedure still --sensor ideal --header ros --time-column millis -o x.csv

# --- stats: time unit, units and the warnings named
expect "stats: ROS %time/stamp in ns, stated" 0 "time column 'field.header.stamp' is read as nanoseconds \(from the column name\)" -- \
  "$IMUCAL" stats --input ros_six.csv
expect "stats: ROS units stated" 0 "column names say accelerometer in m/s\^2, gyroscope in rad/s" -- \
  "$IMUCAL" stats --input ros_six.csv
expect "stats: ROS rate 100 Hz (ns epoch stamps as doubles: 0.25 us steps)" 0 "sample rate: (99\.99[0-9]*|100(\.0+)?) Hz" -- "$IMUCAL" stats --input ros_six.csv
expect "stats: millis stated" 0 "time column 'millis' is read as milliseconds" -- "$IMUCAL" stats --input sketch_six.csv
expect "stats: the banner skipped, --skip-lines named" 0 "sketch_six.csv:4: the header is on line 4; the 3 lines before it .*--skip-lines 3" -- \
  "$IMUCAL" stats --input sketch_six.csv
expect "stats: the cut last line dropped with file:line" 0 "warning: sketch_six.csv:[0-9]+:[0-9]+: .*no line end .*dropped" -- \
  "$IMUCAL" stats --input sketch_six.csv
expect "stats --skip-lines 3: no banner warning" 0 "sample rate: 100" -- "$IMUCAL" stats --input sketch_six.csv --skip-lines 3
if grep -q "the header is on line" out.txt; then bad "--skip-lines silences the banner warning"; else ok "--skip-lines silences the banner warning"; fi
expect "stats --still on PlotJuggler" 0 "still intervals: [1-9][0-9]" -- "$IMUCAL" stats --input pj_mp.csv --still
expect "stats: micros" 0 "time column 'micros' is read as microseconds" -- "$IMUCAL" stats --input sketch_fer.csv
expect "stats: t_ns" 0 "time column 't_ns' is read as nanoseconds" -- "$IMUCAL" stats --input still_ns.csv

# A bad line in the middle stays an error (file:line:column); a cut line with a line end too.
awk 'NR == 20 { print "0.5,1,2"; next } { print }' ros_six.csv > ros_mid.csv
expect "a short line in the middle is an error with file:line:column" 1 "ros_mid.csv:20:4: ragged row: expected 14 fields, found 3" -- \
  "$IMUCAL" stats --input ros_mid.csv
{ cat sketch_six.csv; printf '\n'; } > sketch_cut_nl.csv
expect "a cut last line with a line end is an error" 1 "sketch_cut_nl.csv:[0-9]+:[0-9]+: ragged row" -- \
  "$IMUCAL" stats --input sketch_cut_nl.csv
# A banner before a header of unknown names: the error hints --skip-lines.
{ printf 'MPU6050 connection successful\nready\n'; printf 'a,b,c\n1,2,3\n'; } > banner_unknown.csv
expect "banner + unknown header: hint" 1 "banner_unknown.csv:1:1: no sensor columns.*give --skip-lines 2" -- \
  "$IMUCAL" stats --input banner_unknown.csv
# A banner before headerless data read with --columns: skipped with a warning.
{ printf 'Initializing I2C devices...\nMPU6050 connection successful\n'; tail -n +5 sketch_six.csv | head -300; } > banner_cols.csv
expect "banner + --columns: skipped, --skip-lines 2 named" 0 "banner_cols.csv:3: the first data row is on line 3.*--skip-lines 2" -- \
  "$IMUCAL" stats --input banner_cols.csv --columns millis,ax,ay,az,temp,gx,gy,gz

# --- calibrate, every method, on a non-trivial shape each
"$IMUCAL" simulate --procedure sequence --sensor ideal --header ros --pose +x:6 --pose +y:6 --pose +z:6 -o ros_gs.csv > /dev/null 2>&1
expect "gram-schmidt on ROS (m/s^2): the raw gravity from the names" 0 "raw gravity is 9.80665 \(--input-gravity overrides\)" -- \
  "$IMUCAL" calibrate --input ros_gs.csv -o ros_gs.json
"$IMUCAL" calibrate --input ros_gs.csv --json > ros_gs_report.json 2> /dev/null
near "gram-schmidt on ROS: S = I / 9.80665 (output in g)" "$(jnum ros_gs_report.json "d['calibration']['S'][0][0] if 'calibration' in d else d['matrix'][0][0]")" 0.1019716 0.002
expect "the ROS calibration file says m/s^2 in" 0 '"units": \{"input": "m/s\^2"\}' -- cat ros_gs.json
expect "--input-gravity overrides the names" 1 "" -- \
  "$IMUCAL" calibrate --input ros_gs.csv --input-gravity 1
expect "six-position on ROS" 0 "saved accelerometer calibration to ros_six_cal.json" -- \
  "$IMUCAL" calibrate --method six-position --input ros_six.csv -o ros_six_cal.json
expect "six-position on the sketch (banner, millis, cut line, counts)" 0 "saved accelerometer" -- \
  "$IMUCAL" calibrate --method six-position --input sketch_six.csv --input-gravity 16384 -o sketch_cal.json
"$IMUCAL" calibrate --method six-position --input sketch_six.csv --input-gravity 16384 --json > sk.json 2> /dev/null
near "six-position on the sketch: S(0,0) as the truth" "$(jnum sk.json "d['matrix'][0][0]")" \
  "$(jnum sketch_truth.json "d['accelerometer']['matrix'][0][0]")" 2e-6
expect "multi-position on PlotJuggler (SI): both blocks" 0 "saved accelerometer, gyroscope calibration to pj_cal.json" -- \
  "$IMUCAL" calibrate --method multi-position --input pj_mp.csv -o pj_cal.json
"$IMUCAL" calibrate --method multi-position --input pj_mp.csv --json > pj.json 2> /dev/null
near "multi-position on PlotJuggler: S = I / g" "$(jnum pj.json "d['matrix'][1][1]")" 0.1019716 0.001
expect "ellipsoid on PlotJuggler" 0 "ellipsoid fit" -- \
  "$IMUCAL" calibrate --method ellipsoid --input pj_mp.csv
expect "ferraris on the sketch (micros)" 0 "saved accelerometer, gyroscope calibration to fer_cal.json" -- \
  "$IMUCAL" calibrate --method ferraris --input sketch_fer.csv --gyro-sensitivity 131 -o fer_cal.json
expect "ferraris on ROS: the gyro sensitivity from rad/s" 0 "the turns are checked against 0.0174533 raw units per deg/s" -- \
  bash -c "'$IMUCAL' simulate --procedure ferraris --sensor ideal --header ros -o ros_fer.csv > /dev/null && '$IMUCAL' calibrate --method ferraris --input ros_fer.csv"

# --- session, noise, apply, check-pose
SEQ6=(--pose +z:7 --pose -x:7 --pose +y:7 --pose -y:7 --pose +x:7 --pose -z:7)
"$IMUCAL" simulate --procedure sequence --sensor ideal --header ros "${SEQ6[@]}" -o ros_seq.csv > /dev/null 2>&1
"$IMUCAL" simulate --procedure sequence --header mpu6050-sketch --time-column millis --banner --truncate-last "${SEQ6[@]}" -o sketch_seq.csv > /dev/null 2>&1
expect "session six-position on ROS (SI units given)" 0 "done: six-position" -- \
  "$IMUCAL" session --method six-position --input ros_seq.csv --input-gravity 9.80665 --gyro-units-per-dps 0.0174533 --no-progress
expect "session on the sketch (banner, millis, cut line)" 0 "done: six-position" -- \
  "$IMUCAL" session --method six-position --input sketch_seq.csv --input-gravity 16384 --gyro-units-per-dps 131 --no-progress
# The ideal sensor: 0.005 deg/s/sqrt(Hz) and 200 ug/sqrt(Hz) of white noise.
expect "noise on the ns file with a banner: N of the ideal gyro" 0 "gx: N = (4\.9|5\.0)[0-9]*e-03 " -- \
  "$IMUCAL" noise --input still_ns.csv
"$IMUCAL" simulate --procedure still --sensor ideal --duration-s 300 --header plotjuggler -o pj_still.csv > /dev/null 2>&1
expect "noise on PlotJuggler (SI): N in rad/s" 0 "gx: N = 8\.[5-9][0-9]*e-05 " -- \
  "$IMUCAL" noise --input pj_still.csv --accel-unit mps2 --gyro-unit rads
expect "apply to the sketch file" 0 "imucal: warning: sketch_six.csv:[0-9]+:[0-9]+: .*dropped" -- \
  "$IMUCAL" apply --calibration sketch_cal.json --input sketch_six.csv --output sketch_applied.csv --no-progress
# 3 banner lines, the header, the rows, the cut line (no line end): header + rows out.
if [ "$(wc -l < sketch_applied.csv)" -eq "$(($(wc -l < sketch_six.csv) - 3))" ]; then ok "apply wrote every complete row"; else bad "apply wrote every complete row"; fi
"$IMUCAL" simulate --procedure sequence --sensor ideal --header ros --pose +z:10 --pose +x:3 -o ros_flat.csv > /dev/null 2>&1
expect "check-pose on ROS with its calibration" 0 "target \+z: off by 0\.0[0-9]* deg" -- \
  "$IMUCAL" check-pose --input ros_flat.csv --calibration ros_gs.json --target +z
expect "check-pose on the sketch (longest pose +X up)" 0 "nearest pose +\+X up" -- \
  "$IMUCAL" check-pose --input sketch_six.csv --calibration sketch_cal.json --target +x

# --- session and noise take their units from the column names (as calibrate does): the same
# simulated data (--seed) in SI (ROS, PlotJuggler names) and in g and deg/s give the same result
"$IMUCAL" simulate --procedure sequence --sensor ideal --seed 3 "${SEQ6[@]}" -o g_seq.csv > /dev/null 2>&1
"$IMUCAL" simulate --procedure sequence --sensor ideal --header ros --seed 3 "${SEQ6[@]}" -o ros_seq3.csv > /dev/null 2>&1
expect "session on ROS without unit options: the raw gravity from the names" 0 \
  "the accelerometer columns are in m/s\^2: the raw gravity is 9.80665 \(--input-gravity overrides\)" -- \
  "$IMUCAL" session --input ros_seq3.csv --no-progress -o ros_ses.json
expect "  ... and the gyroscope sensitivity from rad/s" 0 \
  "the gyroscope columns are in rad/s: 0.0174533 raw units per deg/s \(--gyro-units-per-dps overrides\)" -- cat out.txt
expect "  ... the calibration file says m/s^2 in, g out" 0 '"units": \{"input": "m/s\^2", "output": "g"\}' -- cat ros_ses.json
"$IMUCAL" session --input ros_seq3.csv --no-progress --json > ros_ses_events.json 2> /dev/null
"$IMUCAL" session --input g_seq.csv --no-progress --json > g_ses_events.json 2> /dev/null
if python3 - ros_ses_events.json g_ses_events.json <<'PY'
import json, sys
G = 9.80665
def result(path):
    return [json.loads(l) for l in open(path) if l.strip()][-1]
r, g = result(sys.argv[1]), result(sys.argv[2])
assert r["event"] == g["event"] == "result", (r["event"], g["event"])
assert [c["name"] for c in r["captures"]] == [c["name"] for c in g["captures"]]
for cr, cg in zip(r["captures"], g["captures"]):  # the same samples (ROS time is epoch ns)
    assert abs((cr["t_end_s"] - cr["t_begin_s"]) - (cg["t_end_s"] - cg["t_begin_s"])) < 1e-3
for i in range(3):
    assert abs(r["bias"][i] - G * g["bias"][i]) <= 1e-6 * G, ("b", i, r["bias"], g["bias"])
    for j in range(3):  # S maps m/s^2 to g: S_si = S_g / 9.80665
        assert abs(r["matrix"][i][j] * G - g["matrix"][i][j]) <= 1e-6, ("S", i, j)
assert abs(r["rms_after"] - g["rms_after"]) <= 1e-6, (r["rms_after"], g["rms_after"])
PY
then ok "session: ROS (SI) = the same data in g and deg/s (S x 9.80665, b / 9.80665)"; else bad "session: ROS (SI) = the same data in g and deg/s (S x 9.80665, b / 9.80665)"; fi
"$IMUCAL" simulate --procedure ferraris --sensor ideal --header plotjuggler --seed 4 -o pj_fer.csv > /dev/null 2>&1
"$IMUCAL" simulate --procedure ferraris --sensor ideal --seed 4 -o g_fer.csv > /dev/null 2>&1
expect "session ferraris on PlotJuggler (SI) without unit options" 0 "saved accelerometer, gyroscope calibration to pj_fer_ses.json" -- \
  "$IMUCAL" session --method ferraris --input pj_fer.csv --no-progress --still-s 3 -o pj_fer_ses.json
"$IMUCAL" session --method ferraris --input g_fer.csv --no-progress --still-s 3 -o g_fer_ses.json > /dev/null 2>&1
if python3 - pj_fer_ses.json g_fer_ses.json <<'PY'
import json, math, sys
p, g = (json.load(open(f)) for f in sys.argv[1:3])
assert p["accelerometer"]["units"]["input"] == "m/s^2" and p["gyroscope"]["units"]["input"] == "rad/s"
d = math.pi / 180  # omega = S raw: raw in rad/s = raw in deg/s x d, so S_si = S_deg / d
for i in range(3):
    for j in range(3):
        a, b = p["gyroscope"]["matrix"][i][j], g["gyroscope"]["matrix"][i][j] / d
        assert abs(a - b) <= 1e-6 * max(1.0, abs(b)), ("gyro S", i, j, a, b)
        a, b = p["accelerometer"]["matrix"][i][j] * 9.80665, g["accelerometer"]["matrix"][i][j]
        assert abs(a - b) <= 1e-6, ("accel S", i, j, a, b)
PY
then ok "  ... units m/s^2 and rad/s in; S = that of the data in g and deg/s, converted"; else bad "  ... units m/s^2 and rad/s in; S = that of the data in g and deg/s, converted"; fi
expect "session: --input-gravity still overrides the names" 1 "" -- \
  "$IMUCAL" session --input ros_seq3.csv --no-progress --input-gravity 1 --still-s 1000

"$IMUCAL" simulate --procedure still --sensor ideal --duration-s 300 --seed 7 -o g_still.csv > /dev/null 2>&1
"$IMUCAL" simulate --procedure still --sensor ideal --duration-s 300 --seed 7 --header ros -o ros_still.csv > /dev/null 2>&1
expect "noise on ROS without unit options: the units from the names" 0 \
  "gyroscope columns are in rad/s \(from the column names; --gyro-unit overrides\)" -- \
  "$IMUCAL" noise --input ros_still.csv --yaml ros_imu.yaml --random-walk-bound
expect "  ... and N of the ideal gyro in rad/s" 0 "gx: N = 8\.[5-9][0-9]*e-05 rad/s/sqrt\(Hz\)" -- cat out.txt
expect "noise on the same data in g and deg/s" 0 "wrote Kalibr" -- \
  "$IMUCAL" noise --input g_still.csv --yaml g_imu.yaml --random-walk-bound --gyro-unit dps --accel-unit g
expect "noise without units stated nor given: --yaml names both options" 2 \
  "--yaml writes SI units: give the units.*--gyro-unit.*--accel-unit.*g_still.csv do not state them" -- \
  "$IMUCAL" noise --input g_still.csv --yaml x.yaml
if python3 - ros_imu.yaml g_imu.yaml <<'PY'
import re, sys
def numbers(path):
    out = {}
    for line in open(path):
        m = re.match(r"^(\w+):\s*([-+0-9.eE]+)", line)
        if m and m.group(1) != "update_rate":  # ROS: 99.99999992 Hz from ns stamps as doubles
            out[m.group(1)] = float(m.group(2))
    return out
r, g = numbers(sys.argv[1]), numbers(sys.argv[2])
assert len(r) >= 4 and r.keys() == g.keys(), (r, g)
for k in r:
    assert abs(r[k] - g[k]) <= 1e-6 * abs(g[k]), (k, r[k], g[k])
PY
then ok "noise: the Kalibr yaml of ROS (SI) = that of the data in g and deg/s"; else bad "noise: the Kalibr yaml of ROS (SI) = that of the data in g and deg/s"; fi
"$IMUCAL" noise --input ros_still.csv --json > ros_noise.json 2> /dev/null
"$IMUCAL" noise --input g_still.csv --json --gyro-unit dps --accel-unit g > g_noise.json 2> /dev/null
if python3 - ros_noise.json g_noise.json <<'PY'
import json, math, sys
r, g = (json.load(open(p)) for p in sys.argv[1:3])
f = {"gyroscope": math.pi / 180, "accelerometer": 9.80665}
units = {"gyroscope": "rad/s", "accelerometer": "m/s^2"}
assert len(r["axes"]) == len(g["axes"]) == 6
for ar, ag in zip(r["axes"], g["axes"]):
    assert ar["channel"] == ag["channel"] and ar["unit"] == units[ar["sensor"]], ar
    a, b = ar["white_noise"]["value"], ag["white_noise"]["value"] * f[ar["sensor"]]
    assert abs(a - b) <= 1e-6 * b, (ar["channel"], a, b)
PY
then ok "noise --json: ROS N in rad/s and m/s^2 = the g, deg/s figures converted"; else bad "noise --json: ROS N in rad/s and m/s^2 = the g, deg/s figures converted"; fi
"$IMUCAL" simulate --procedure still --sensor ideal --duration-s 300 --seed 7 --header plotjuggler -o pj_still7.csv > /dev/null 2>&1
expect "noise on PlotJuggler names: the units from the names too" 0 "ax: N = 1\.9[0-9]*e-03 m/s\^2/sqrt\(Hz\)" -- \
  "$IMUCAL" noise --input pj_still7.csv
expect "noise: --gyro-unit still overrides the names" 0 "gx: N = 8\.[5-9][0-9]*e-05 deg/s/sqrt\(Hz\)" -- \
  "$IMUCAL" noise --input pj_still7.csv --gyro-unit dps

# --- several --input
P1=(--pose +x:4 --pose -x:4 --pose +y:4 --pose -y:4 --pose +z:4)
P2=(--pose -z:4 --pose 1,1,1:4 --pose -1,1,1:4 --pose 1,-1,1:4 --pose 1,1,-1:4 --pose -1,-1,1:4)
"$IMUCAL" simulate --procedure sequence --sensor ideal --header ros "${P1[@]}" -o part1.csv > /dev/null 2>&1
"$IMUCAL" simulate --procedure sequence --sensor ideal --header plotjuggler --seed 5 "${P2[@]}" -o part2.csv > /dev/null 2>&1
expect "one part alone has too few poses" 1 "need at least 9" -- \
  "$IMUCAL" calibrate --method multi-position --input part1.csv
expect "multi-position on the union of two files" 0 "2 recordings fitted together; still intervals per input: part1.csv: 5, part2.csv: 6" -- \
  "$IMUCAL" calibrate --method multi-position --input part1.csv --input part2.csv -o union.json
"$IMUCAL" calibrate --method multi-position --input part1.csv --input part2.csv --json > union_report.json 2> /dev/null
near "the union fit: S = I / g" "$(jnum union_report.json "d['matrix'][2][2]")" 0.1019716 0.001
expect "the union report lists the inputs" 0 '"still_intervals": 6' -- cat union_report.json
expect "union: the gyroscope is not fitted across files, said" 0 "the gyroscope is not calibrated from several recordings" -- \
  "$IMUCAL" calibrate --method multi-position --input part1.csv --input part2.csv
expect "union: too few poses, counted per file" 1 "only 5 distinct directions.*still intervals per --input: part1.csv: 5, part1b.csv: 5" -- \
  bash -c "cp part1.csv part1b.csv && '$IMUCAL' calibrate --method multi-position --input part1.csv --input part1b.csv"
printf 't,ax,ay,az\n0,0,0,1\n0.01,0,abc,1\n' > broken.csv
expect "union: a bad file is named" 1 "broken.csv:3:" -- \
  "$IMUCAL" calibrate --method multi-position --input part1.csv --input broken.csv
expect "union: units must agree" 1 "--input sketch_six.csv: its column names state other units" -- \
  "$IMUCAL" calibrate --method multi-position --input part1.csv --input sketch_six.csv
expect "ellipsoid on two files" 0 "2 recordings fitted together; points per input" -- \
  "$IMUCAL" calibrate --method ellipsoid --input part1.csv --input part2.csv
expect "six-position rejects several inputs" 2 "--method six-position calibrates from one recording; 2 --input are fitted together only by multi-position and ellipsoid" -- \
  "$IMUCAL" calibrate --method six-position --input part1.csv --input part2.csv
expect "gram-schmidt rejects several inputs" 2 "--method gram-schmidt calibrates from one recording" -- \
  "$IMUCAL" calibrate --input part1.csv --input part2.csv
expect "stats reads one recording" 2 "--input: 2 files given; imucal stats reads one recording" -- \
  "$IMUCAL" stats --input part1.csv --input part2.csv
expect "noise reads one recording" 2 "--input: 2 files given; imucal noise reads one recording" -- \
  "$IMUCAL" noise --input part1.csv part2.csv
expect "the same input twice" 2 "--input part1.csv is given twice" -- \
  "$IMUCAL" calibrate --method multi-position --input part1.csv --input part1.csv
expect "--output over one of several inputs is refused" 1 "part2.csv" -- \
  "$IMUCAL" calibrate --method multi-position --input part1.csv --input part2.csv -o part2.csv

# --- batch: --output-dir, one calibration per input
mkdir -p cals in2
cp ros_six.csv in2/ros_six.csv
"$IMUCAL" simulate --procedure six-position --header mpu6050-sketch --seed 9 -o sketch2.csv > /dev/null 2>&1
expect "batch six-position: one calibration per input" 0 "== sketch2.csv -> cals/sketch2.json" -- \
  "$IMUCAL" calibrate --method six-position --input sketch_six.csv --input sketch2.csv --input-gravity 16384 --output-dir cals
if [ -s cals/sketch_six.json ] && [ -s cals/sketch2.json ]; then ok "batch wrote both"; else bad "batch wrote both"; fi
expect "batch: one fails, the other is written, the failure named" 1 "1 of 2 inputs were not calibrated: ros_six.csv" -- \
  "$IMUCAL" calibrate --method six-position --input ros_six.csv --input sketch_six.csv --input-gravity 16384 --replace --output-dir cals
"$IMUCAL" calibrate --method six-position --input ros_six.csv --output-dir cals > /dev/null 2>&1
near "batch per file = the single calibration" "$(jnum cals/ros_six.json "d['accelerometer']['matrix'][0][0]")" \
  "$(jnum ros_six_cal.json "d['accelerometer']['matrix'][0][0]")" 0
expect "batch: two inputs of one name are refused" 2 "would both be calibrated into cals/ros_six.json" -- \
  "$IMUCAL" calibrate --method six-position --input ros_six.csv --input in2/ros_six.csv --output-dir cals
cp ros_six.csv evil.json
expect "batch never writes over an input" 1 "--output-dir .*evil.json" -- \
  "$IMUCAL" calibrate --method six-position --input evil.json --output-dir .
expect "evil.json is intact" 0 "same" -- bash -c "cmp evil.json ros_six.csv && echo same"
expect "batch: not a directory" 1 "--output-dir nodir is not a directory" -- \
  "$IMUCAL" calibrate --method six-position --input ros_six.csv --output-dir nodir
expect "batch: --json refused" 2 "--json goes with one calibration" -- \
  "$IMUCAL" calibrate --method six-position --input ros_six.csv --output-dir cals --json

# --- real data (IMUCAL_DATA_DIR), where a shape applies
D="${IMUCAL_DATA_DIR:-}"
if [ -n "$D" ] && [ -f "$D/icm20948_magneto/icm_20948_cal_mag.csv" ] && [ -f "$D/mpu6050_static/mpu6050_static_z-pointing-front-and-x-up.csv" ]; then
  M="$D/icm20948_magneto/icm_20948_cal_mag.csv"
  head -n 150 "$M" > mag_a.csv
  tail -n +151 "$M" > mag_b.csv
  "$IMUCAL" calibrate --method ellipsoid --channel mag --columns mx,my,mz --input "$M" --json > mag_whole.json 2> /dev/null
  expect "real: ellipsoid mag on the two halves of the ICM-20948 file" 0 "points per input: mag_a.csv: 150, mag_b.csv: 150" -- \
    "$IMUCAL" calibrate --method ellipsoid --channel mag --columns mx,my,mz --input mag_a.csv --input mag_b.csv
  "$IMUCAL" calibrate --method ellipsoid --channel mag --columns mx,my,mz --input mag_a.csv --input mag_b.csv --json > mag_halves.json 2> /dev/null
  near "real: the halves give the whole file's fit (A^-1 00)" "$(jnum mag_halves.json "d['matrix'][0][0]")" "$(jnum mag_whole.json "d['matrix'][0][0]")" 1e-12
  near "real: the halves give the whole file's fit (b z)" "$(jnum mag_halves.json "d['bias'][2]")" "$(jnum mag_whole.json "d['bias'][2]")" 1e-9
  mkdir -p realcals
  expect "real: batch ellipsoid, one per half" 0 "== mag_b.csv -> realcals/mag_b.json" -- \
    "$IMUCAL" calibrate --method ellipsoid --channel mag --columns mx,my,mz --input mag_a.csv --input mag_b.csv --output-dir realcals
  S="$D/mpu6050_static/mpu6050_static_z-pointing-front-and-x-up.csv"
  S2="$D/mpu6050_static/mpu6050_static_z-pointing-front-and-y-down.csv"
  expect "real: two static files are two poses, counted per file" 1 "in the 2 inputs \(.*x-up.csv: 1, .*y-down.csv: 1\)" -- \
    "$IMUCAL" calibrate --method multi-position --input "$S" --input "$S2"
  n=$(wc -c < "$S")
  head -c $((n - 30)) "$S" > static_cut.csv
  expect "real: the static file cut mid-write is read, the line dropped" 0 "static_cut.csv:13182:[0-9]+: .*dropped" -- \
    "$IMUCAL" stats --input static_cut.csv
  { printf 'Initializing I2C devices...\nTesting device connections...\nMPU6050 connection successful\n'; cat "$S"; } > static_banner.csv
  expect "real: the static file after a banner" 0 "--skip-lines 3" -- "$IMUCAL" stats --input static_banner.csv
  expect "real: check-pose after a banner" 0 "target -x: off by [0-9.]+ deg \(tolerance 10.000 deg\) -> OK" -- "$IMUCAL" check-pose --input static_banner.csv --target -x --tolerance-deg 10
else
  echo "skip real data: IMUCAL_DATA_DIR (${D:-unset}) lacks icm20948_magneto or mpu6050_static"
fi

cli_test_finish
