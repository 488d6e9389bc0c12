#!/usr/bin/env bash
# End-to-end checks of `imucal noise` on still recordings of the simulator
# (`imucal simulate --procedure still --noise`): white noise + rate random walk of known
# density on every axis; the Kalibr yaml keys and values (SI units), the CSV
# curves, the JSON report; bad input: too short, time not increasing, an
# unknown channel, missing units for --yaml, a random walk not reached.
# Usage: noise_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# still FILE SECONDS [K_SCALE]: `imucal simulate --procedure still --sensor ideal`,
# columns t,ax,ay,az,gx,gy,gz in g and deg/s at 100 Hz, each channel replaced by
# the library's noise simulator (--noise CH:N:K:BIAS): gyro axis i: N = 0.01*(i+1)
# deg/s/sqrt(Hz), K = 0.004*(i+1)*K_SCALE deg/s/sqrt(s); accel axis i: N = 1e-4*(i+1)
# g/sqrt(Hz), K = 4e-5*(i+1)*K_SCALE g/sqrt(s); az reads +1 g.
still() {
  local k="${3:-1}"
  "$IMUCAL" simulate --procedure still --sensor ideal --duration-s "$2" -o "$1" \
    --noise ax:1e-4:$(awk -v k="$k" 'BEGIN { print 4e-5 * k }'):0 \
    --noise ay:2e-4:$(awk -v k="$k" 'BEGIN { print 8e-5 * k }'):0 \
    --noise az:3e-4:$(awk -v k="$k" 'BEGIN { print 1.2e-4 * k }'):1 \
    --noise gx:0.01:$(awk -v k="$k" 'BEGIN { print 0.004 * k }'):0.1 \
    --noise gy:0.02:$(awk -v k="$k" 'BEGIN { print 0.008 * k }'):-0.2 \
    --noise gz:0.03:$(awk -v k="$k" 'BEGIN { print 0.012 * k }'):0.05 > /dev/null
}
still still.csv 1200 || { bad "generate"; cli_test_finish; exit; }

expect "report names every axis and figure" 0 "gz: N = " -- \
  "$IMUCAL" noise --input still.csv
grep -q "ax: N = " out.txt && grep -q "K = " out.txt && ok "report has accel and K" || bad "report has accel and K"

expect "yaml, csv and json" 0 '"rate_random_walk"' -- \
  "$IMUCAL" noise --input still.csv --gyro-unit dps --accel-unit g --yaml imu.yaml --csv adev.csv --json
cp out.txt report.json

# yaml: keys present, values within tolerance of the largest axis in SI
python3 - <<'PY' >> out.txt 2>&1 && ok "yaml values in SI" || bad "yaml values in SI"
import math, re, sys
y = dict(re.findall(r"^(\w+): *([^ #\n]+)", open("imu.yaml").read(), re.M))
want = {
  "gyroscope_noise_density": (0.03 * math.pi / 180, 0.05),
  "gyroscope_random_walk": (0.012 * math.pi / 180, 0.30),
  "accelerometer_noise_density": (3e-4 * 9.80665, 0.05),
  "accelerometer_random_walk": (1.2e-4 * 9.80665, 0.30),
  "update_rate": (100.0, 1e-6),
}
bad = False
for key, (v, tol) in want.items():
    got = float(y[key])
    print(key, got, v, got / v)
    if abs(got / v - 1) > tol: bad = True
if y.get("rostopic") != "/imu0": bad = True
sys.exit(1 if bad else 0)
PY

# csv: header and one row per octave tau with increasing tau
python3 - <<'PY' >> out.txt 2>&1 && ok "csv curves" || bad "csv curves"
import csv, sys
rows = list(csv.DictReader(open("adev.csv")))
h = list(rows[0].keys())
assert h[:3] == ["tau_s", "m", "terms"], h
for c in ["ax", "ay", "az", "gx", "gy", "gz"]:
    assert c + "_adev" in h and c + "_rel_error" in h, h
ms = [int(r["m"]) for r in rows]
assert ms == [2 ** i for i in range(len(ms))], ms
assert abs(float(rows[0]["tau_s"]) - 0.01) < 1e-9
# white noise at tau0: adev(m=1) = N / sqrt(tau0) for gx: 0.01 / sqrt(0.01) = 0.1 deg/s
assert abs(float(rows[0]["gx_adev"]) / 0.1 - 1) < 0.02, rows[0]["gx_adev"]
PY

# json: figures with units, values within tolerance
python3 - <<'PY' >> out.txt 2>&1 && ok "json figures" || bad "json figures"
import json
j = json.load(open("report.json"))
assert j["samples"] == 120000 and abs(j["sample_rate_hz"] - 100) < 1e-6
ax = {a["channel"]: a for a in j["axes"]}
assert ax["gy"]["unit"] == "deg/s" and ax["ay"]["unit"] == "g"
assert ax["gy"]["white_noise_unit"] == "deg/s/sqrt(Hz)"
assert abs(ax["gy"]["white_noise"]["value"] / 0.02 - 1) < 0.05, ax["gy"]["white_noise"]
assert ax["gy"]["white_noise"]["status"] == "ok"
assert abs(ax["az"]["white_noise"]["value"] / 3e-4 - 1) < 0.05
assert ax["gz"]["rate_random_walk"]["status"] == "ok"
assert abs(ax["gz"]["rate_random_walk"]["value"] / 0.012 - 1) < 0.3, ax["gz"]["rate_random_walk"]
PY

# the same recording as raw unsigned counts (zero at 32768; 4770 counts per rad/s, 414 per
# m/s^2; rounded to whole counts): the same Kalibr figures within the quantisation
awk -F, -v OFS=, 'function r(x) { return x < 0 ? -int(0.5 - x) : int(x + 0.5) }
  NR > 1 { for (i = 2; i <= 4; ++i) $i = r(32768 + $i * 9.80665 * 414)
           for (i = 5; i <= 7; ++i) $i = r(32768 + $i * atan2(0, -1) / 180 * 4770) } 1' \
  still.csv > counts.csv
expect "raw counts with scales" 0 "wrote Kalibr" -- \
  "$IMUCAL" noise --input counts.csv --gyro-unit counts --gyro-scale 4770 --accel-unit counts \
  --accel-scale 414 --yaml counts.yaml
python3 - <<'PY' >> out.txt 2>&1 && ok "counts yaml matches" || bad "counts yaml matches"
import re, sys
def kv(p): return dict(re.findall(r"^(\w+): *([^ #\n]+)", open(p).read(), re.M))
a, b = kv("imu.yaml"), kv("counts.yaml")
worst = max(abs(float(b[k]) / float(a[k]) - 1) for k in a if k != "rostopic")
print("worst relative difference", worst)
sys.exit(0 if worst < 0.02 else 1)
PY

# only some channels
expect "channels subset" 0 "gz: N" -- "$IMUCAL" noise --input still.csv --channels gz,ax
grep -q "gx:" out.txt && bad "channels subset leaves gx out" || ok "channels subset leaves gx out"

# bad input
expect "unknown channel" 1 "--channels: unknown channel 'gq'" -- \
  "$IMUCAL" noise --input still.csv --channels gx,gq
still short.csv 1
expect "too short says how long" 1 "too short .*1 s \(100 samples at 100 Hz\).*at least 2.56 s" -- \
  "$IMUCAL" noise --input short.csv
# data row 50 repeats the time stamp of row 49
awk -F, -v OFS=, 'NR == 51 { t = $1 } NR == 52 { $1 = t } 1' short.csv > repeat.csv
expect "time not increasing" 1 "repeat.csv:52.*(increase|not after)" -- \
  "$IMUCAL" noise --input repeat.csv
expect "yaml needs units" 2 "--gyro-unit" -- "$IMUCAL" noise --input still.csv --yaml x.yaml
[ -e x.yaml ] && bad "no yaml written on a usage error" || ok "no yaml written on a usage error"
expect "bad unit" 2 "gyro-unit" -- "$IMUCAL" noise --input still.csv --gyro-unit furlongs
expect "counts without scale" 2 "--gyro-scale" -- \
  "$IMUCAL" noise --input still.csv --gyro-unit counts --accel-unit g --yaml x.yaml
expect "output is the input" 1 "same file" -- \
  "$IMUCAL" noise --input still.csv --csv still.csv
head -c 100 still.csv | grep -q "^t,ax" && ok "input kept" || bad "input kept"

# white noise only (K_SCALE 0) over 10 min: the random walk is not reached
still white.csv 600 0
expect "not reached is said" 0 "K not reached: .*record longer than 1200 s" -- \
  "$IMUCAL" noise --input white.csv --channels gx
expect "yaml refuses a random walk not reached" 1 "rate random walk not reached.*--random-walk-bound" -- \
  "$IMUCAL" noise --input white.csv --gyro-unit dps --accel-unit g --yaml w.yaml
[ -e w.yaml ] && bad "no yaml written on refusal" || ok "no yaml written on refusal"
expect "yaml with the bound, marked" 0 "wrote Kalibr" -- \
  "$IMUCAL" noise --input white.csv --gyro-unit dps --accel-unit g --yaml w.yaml --random-walk-bound
grep -q "gyroscope_random_walk: .*UPPER BOUND" w.yaml && ok "bound marked in yaml" || bad "bound marked in yaml"

cli_test_finish
