#!/usr/bin/env bash
# End-to-end checks of `imucal calibrate` for every method: what it prints and
# emits as JSON (intervals, parameters with uncertainties, residuals before and
# after) and its errors on bad input (too few still intervals, poses not
# distinct, input already calibrated, NaN/Inf).
# Usage: calibrate_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# check NAME FILE PYTHON -- runs the Python snippet with the JSON document of FILE as `d`
check() {
  local name="$1" file="$2" code="$3"
  if python3 -c "import json,sys,math
d = json.load(open('$file'))
$code" 2> py.txt; then ok "$name"; else bad "$name"; sed 's/^/     | /' py.txt | head -5; fi
}

# gen FILE KIND: a raw-count recording (16384 LSB/g, 100 Hz, t,ax,ay,az) of a
# sensor with a known error held still for 3 s in each pose, with 1 s of
# motion (large random accelerations) between the poses. KIND: six (the six
# axis poses), multi (14 well-spread poses), two (two orientations, 10 times).
gen() {
  python3 - "$1" "$2" <<'PY'
import math, random, sys
path, kind = sys.argv[1], sys.argv[2]
random.seed(7)
lsb = 16384.0
b = (500.0, -300.0, 700.0)                       # bias, counts
A = ((1.02, 0.01, -0.005), (0.0, 0.98, 0.015), (0.0, 0.0, 1.01))  # raw = lsb * A f + b
def raw(f):
    return [lsb * sum(A[i][k] * f[k] for k in range(3)) + b[i] for i in range(3)]
if kind == "six":
    ups = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
elif kind == "two":
    ups = [(0, 0, 1), (1, 0, 0)] * 5
else:
    n = 14
    ups = []
    for i in range(n):                             # Fibonacci sphere
        z = 1 - 2 * (i + 0.5) / n
        r = math.sqrt(1 - z * z)
        a = i * math.pi * (3 - math.sqrt(5))
        ups.append((r * math.cos(a), r * math.sin(a), z))
t = 0
with open(path, "w") as f:
    f.write("t,ax,ay,az\n")
    for k, u in enumerate(ups):
        m = raw(u)
        for _ in range(300):
            f.write("%.2f,%.1f,%.1f,%.1f\n" % ((t / 100.0,) + tuple(round(v + random.gauss(0, 65)) for v in m)))
            t += 1
        if k + 1 < len(ups):
            for _ in range(100):
                f.write("%.2f,%.1f,%.1f,%.1f\n" % ((t / 100.0,) + tuple(random.uniform(-16000, 16000) for _ in range(3))))
                t += 1
PY
}

gen six.csv six
gen multi.csv multi
gen two.csv two
[ -s six.csv ] && [ -s multi.csv ] && [ -s two.csv ] && ok "recordings generated" || bad "recordings generated"

# --- six-position: intervals, parameters with uncertainties, residuals before/after
expect "six-position prints intervals, bias and its uncertainty, residuals" 0 \
  "still intervals: 6" -- "$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384
grep -q "bias u (1 sigma)" out.txt && grep -q "u(S) (1 sigma)" out.txt && ok "six-position prints u(b) and u(S)" \
  || bad "six-position prints u(b) and u(S)"
grep -Eq "RMS before [0-9.e+-]+ \(raw units\), after [0-9.e+-]+" out.txt && ok "six-position prints residuals before/after" \
  || bad "six-position prints residuals before/after"
"$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384 --json > six.json 2> err.txt
check "six-position --json: intervals, bias near truth, u(b), residuals" six.json "
assert len(d['still_detection']['intervals']) == 6
assert all(abs(x - y) < 20 for x, y in zip(d['bias'], (500, -300, 700))), d['bias']
assert all(0 < u < 20 for u in d['bias_u'])
q = d['quality']
assert q['count'] == 6 and q['rms_before'] > 100 and q['rms_after'] < 2e-3, q"

# --- multi-position: the same, plus solver figures
expect "multi-position prints intervals, sigmas, solver and residuals" 0 "still intervals: 14" -- \
  "$IMUCAL" calibrate --method multi-position --input multi.csv --input-gravity 16384 --output mp.json
grep -q "bias sigma" out.txt && grep -q "scale sigma (ppm)" out.txt && grep -Eq "[0-9]+ iterations, cost" out.txt \
  && grep -q "RMS before" out.txt && ok "multi-position prints sigmas, iterations, cost, residuals" \
  || bad "multi-position prints sigmas, iterations, cost, residuals"
"$IMUCAL" calibrate --method multi-position --input multi.csv --input-gravity 16384 --json > mp_out.json 2> err.txt
check "multi-position --json: intervals, bias near truth, uncertainty, solver, residuals" mp_out.json "
assert len(d['still_detection']['intervals']) == 14
assert all(abs(x - y) < 30 for x, y in zip(d['bias'], (500, -300, 700))), d['bias']
u = d['uncertainty']
assert all(0 < s < 30 for s in u['bias']) and all(0 < s < 5000 for s in u['scale_ppm'])
assert d['iterations'] > 0 and d['final_cost'] >= 0 and d['solver_status'].startswith('converged')
q = d['quality']
assert q['count'] == 14 and q['rms_before'] > 100 and q['rms_after'] < 2e-3, q"

# --- too few still intervals: found vs needed
expect "multi-position on 6 poses says found 6, need 9" 1 "found 6 still intervals.*need at least 9" -- \
  "$IMUCAL" calibrate --method multi-position --input six.csv --input-gravity 16384
expect "demo writes a 3-pose table recording" 0 "(saved accelerometer calibration to|updated accelerometer block of) demo-cal.json" -- \
  "$IMUCAL" demo --recording demo.csv --output demo-cal.json
expect "six-position on a 3-pose table recording says found 3, need 6" 1 \
  "found 3 still interval\(s\), need at least 6" -- \
  "$IMUCAL" calibrate --method six-position --input demo.csv --input-gravity 16384
expect "gram-schmidt on 6 poses names what it found" 1 "need the 3 poses.*found 6 still interval" -- \
  "$IMUCAL" calibrate --method gram-schmidt --input six.csv --input-gravity 16384

# --- poses not distinct
expect "multi-position on two repeated orientations counts the distinct directions" 1 \
  "only 2 distinct directions" -- \
  "$IMUCAL" calibrate --method multi-position --input two.csv --input-gravity 16384
expect "gram-schmidt with three segments of one pose says they are not distinct" 1 "deg apart" -- \
  "$IMUCAL" calibrate --input demo.csv --input-gravity 16384 --segments 100:300,350:550,600:780 \
  --bias 573,-344,770

# --- input already calibrated: said, and still succeeds
"$IMUCAL" apply --input demo.csv --calibration demo-cal.json --output calibrated.csv > out.txt 2>&1 \
  && ok "demo recording calibrated" || bad "demo recording calibrated"
expect "gram-schmidt on an already calibrated recording says so and succeeds" 0 \
  "input already calibrated" -- "$IMUCAL" calibrate --method gram-schmidt --input calibrated.csv \
  --output again.json
[ -s again.json ] && ok "the calibration of calibrated data is saved" || bad "the calibration of calibrated data is saved"
"$IMUCAL" calibrate --method gram-schmidt --input calibrated.csv --json > gs_again.json 2> err.txt
check "gram-schmidt --json carries the already-calibrated warning" gs_again.json "
assert any('already calibrated' in w for w in d['warnings']), d['warnings']"

# --- gram-schmidt: the parameters with their propagated uncertainties, residuals before/after
expect "gram-schmidt prints u(S), u(b), the axis-angle and sensitivity u, residuals" 0 \
  "u\(S\) \(1 sigma\)" -- "$IMUCAL" calibrate --method gram-schmidt --input demo.csv --input-gravity 16384
grep -q "bias u (1 sigma)" out.txt && grep -q "u (1 sigma, ppm)" out.txt \
  && grep -Eq "RMS before [0-9.e+-]+ \(raw units\), after" out.txt \
  && ok "gram-schmidt prints u(b), u(sensitivity) and the residuals" \
  || bad "gram-schmidt prints u(b), u(sensitivity) and the residuals"
"$IMUCAL" calibrate --method gram-schmidt --input demo.csv --input-gravity 16384 --json > gs.json 2> err.txt
check "gram-schmidt --json: uncertainty of S (lower triangle), b, sensitivity, angles; residuals" gs.json "
u = d['uncertainty']
m = u['matrix']
assert m == d['matrix_u']
assert all(m[i][j] == 0 for i in range(3) for j in range(3) if j > i), m
# u(S) of a 16384 LSB/g sensor, 7.8 s per pose: about 1e-8 g per count (1.7e-4 relative)
assert all(2e-9 < m[i][j] < 5e-8 for i in range(3) for j in range(i + 1)), m
assert all(abs(x - y) < 1e-9 for x, y in zip(u['bias'], d['bias_u'])) and all(0.5 < x < 5 for x in u['bias'])
assert all(50 < x < 500 for x in u['sensitivity_ppm']) and all(0.002 < x < 0.03 for x in u['axis_angles_deg'])
q = d['quality']
assert q['count'] == 3 and q['rms_before'] > 100 and q['rms_after'] < 1e-9, q"

# --- ellipsoid: a simulated hand-held session over the whole sphere (`imucal simulate`,
# 41 poses, raw counts, 65 counts of noise per axis), every 10th sample (5020 points)
"$IMUCAL" simulate --procedure multi-position --seed 11 -o tumble_full.csv --truth tumble_truth.json \
  > /dev/null || bad "simulate the tumble"
awk -F, -v OFS=, 'NR == 1 || NR % 10 == 2 { print $1, $2, $3, $4 }' tumble_full.csv > tumble.csv
expect "ellipsoid prints the centre sigma, u(A^-1) and the scale sigma" 0 "u\(A\^-1\) \(1 sigma\)" -- \
  "$IMUCAL" calibrate --method ellipsoid --input tumble.csv
grep -q "centre sigma" out.txt && grep -q "scale sigma (ppm)" out.txt && grep -q "RMS before" out.txt \
  && ok "ellipsoid prints centre sigma, scale sigma, residuals" \
  || bad "ellipsoid prints centre sigma, scale sigma, residuals"
"$IMUCAL" calibrate --method ellipsoid --input tumble.csv --json > ell.json 2> err.txt
check "ellipsoid --json: centre within its sigma of the truth, u(A^-1), scale ppm, residual sigma" ell.json "
u = d['uncertainty']
assert u['bias'] == d['bias_u'] and u['matrix'] == d['matrix_u']
# 65 counts of noise per axis, 5020 points: about 65 / sqrt(5020 / 3) = 1.6 counts
assert all(0.5 < s < 10 for s in u['bias']), u['bias']
truth = json.load(open('tumble_truth.json'))['accelerometer']['bias']
assert all(abs(x - y) < 5 * s for x, y, s in zip(d['bias'], truth, u['bias'])), (d['bias'], truth, u['bias'])
assert all(0 < s < 1e-6 for row in u['matrix'] for s in row), u['matrix']
assert all(20 < s < 2000 for s in u['scale_ppm']) and u['dof'] == 5020 - 9
assert abs(u['residual_std'] - 65 / 16384) < 0.5e-3, u['residual_std']
assert d['quality']['rms_after'] < 5e-3"

# --- NaN / Inf anywhere: file, line, column
printf 't,ax,ay,az\n0,0,0,1\n0.01,0,nan,1\n0.02,0,0,1\n' > nan.csv
expect "NaN in a recording is named with line and column" 1 "nan.csv:3.*NaN" -- \
  "$IMUCAL" calibrate --method multi-position --input nan.csv
printf 't,ax,ay,az\n0,0,0,1\n0.01,0,0,1\n0.02,inf,0,1\n' > inf.csv
expect "Inf in a recording is named with line and column" 1 "inf.csv:4.*Inf" -- \
  "$IMUCAL" calibrate --method six-position --input inf.csv
printf 't,ax,ay,az\n0,0,0,1\n0.01,0,0,1e999\n' > big.csv
expect "an overflowing value is named" 1 "big.csv:3.*overflow" -- \
  "$IMUCAL" calibrate --method ellipsoid --input big.csv

# --- issue 14 (methods): raw unsigned counts with the zero at 32768 and ~4065 counts per g
# (a zero offset of 8 g, the format of imu_tk's sample data), overlapping segments, units in words.
# gen_raw FILE KIND: KIND multi (41 hand-held poses, the first 10 s), six (the six axis
# poses), table (+x, +y, +Z up); still 3 s, 2 s of hand motion between poses (t,ax,ay,az).
gen_raw() {
  python3 - "$1" "$2" <<'PY'
import math, random, sys
path, kind = sys.argv[1], sys.argv[2]
random.seed(14)
zero, lsb = 32768.0, 4065.0
b = (zero + 120.0, zero - 85.0, zero + 160.0)           # zero offset plus a bias, counts
A = ((1.02, 0.0, 0.0), (0.012, 0.985, 0.0), (-0.008, 0.015, 1.01))   # lower triangular
def raw(f):
    return [lsb * sum(A[i][k] * f[k] for k in range(3)) + b[i] for i in range(3)]
if kind == "six":
    ups = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
elif kind == "table":
    ups = [(1, 0, 0), (0, 1, 0), (0, 0, 1)]
else:
    n = 41
    ups = []
    for i in range(n):                             # Fibonacci sphere
        z = 1 - 2 * (i + 0.5) / n
        r = math.sqrt(1 - z * z)
        a = i * math.pi * (3 - math.sqrt(5))
        ups.append((r * math.cos(a), r * math.sin(a), z))
t = 0
with open(path, "w") as f:
    f.write("t,ax,ay,az\n")
    for k, u in enumerate(ups):
        m = raw(u)
        for _ in range(1000 if (kind == "multi" and k == 0) else 300):
            f.write("%.2f,%d,%d,%d\n" % ((t / 100.0,) + tuple(int(round(v + random.gauss(0, 16))) for v in m)))
            t += 1
        if k + 1 < len(ups):
            for _ in range(200):
                f.write("%.2f,%d,%d,%d\n" % ((t / 100.0,) + tuple(int(zero + random.uniform(-8000, 8000)) for _ in range(3))))
                t += 1
PY
}
gen_raw raw_multi.csv multi
gen_raw raw_six.csv six
gen_raw raw_table.csv table
[ -s raw_multi.csv ] && [ -s raw_six.csv ] && [ -s raw_table.csv ] && ok "raw unsigned-count recordings generated" \
  || bad "raw unsigned-count recordings generated"
expect "multi-position on raw unsigned counts (zero at 32768) finds 41 distinct poses" 0 \
  "41 poses, 41 distinct directions" -- \
  "$IMUCAL" calibrate --method multi-position --input raw_multi.csv --input-gravity 4065
"$IMUCAL" calibrate --method multi-position --input raw_multi.csv --input-gravity 4065 --json > raw_mp.json 2> err.txt
check "multi-position on raw unsigned counts: the bias holds the 32768 offset, residual at the noise" raw_mp.json "
assert d['distinct_directions'] == 41, d['distinct_directions']
assert all(abs(x - y) < 10 for x, y in zip(d['bias'], (32888, 32683, 32928))), d['bias']
assert d['quality']['rms_after'] < 2e-3, d['quality']"
expect "six-position on raw unsigned counts finds the six poses" 0 "still intervals: 6" -- \
  "$IMUCAL" calibrate --method six-position --input raw_six.csv --input-gravity 4065
"$IMUCAL" calibrate --method six-position --input raw_six.csv --input-gravity 4065 --json > raw_six.json 2> err.txt
check "six-position on raw unsigned counts: bias near the truth" raw_six.json "
assert all(abs(x - y) < 10 for x, y in zip(d['bias'], (32888, 32683, 32928))), d['bias']"
expect "gram-schmidt on raw unsigned counts finds +X, +Y, +Z up" 0 "RMS before" -- \
  "$IMUCAL" calibrate --method gram-schmidt --input raw_table.csv --input-gravity 4065
expect "gram-schmidt on raw counts without --input-gravity names the option and suggests 4096" 1 \
  "gravity in the input's units \(--input-gravity\) 1 .*near 4096 counts per g" -- \
  "$IMUCAL" calibrate --method gram-schmidt --input raw_table.csv
grep -q "input_gravity" out.txt && bad "the message names no library field" || ok "the message names no library field"
expect "six-position on raw counts without --input-gravity names the option" 0 "still intervals: 6" -- \
  "$IMUCAL" calibrate --method six-position --input raw_six.csv
expect "gram-schmidt with identical segments says they are identical" 1 \
  "segment 1 \(\+X up\) \[100, 700\) and segment 2 \(\+Y up\) \[100, 700\) are identical" -- \
  "$IMUCAL" calibrate --input demo.csv --input-gravity 16384 --segments 100:700,100:700,1200:1800
expect "gram-schmidt with overlapping segments names the shared samples" 1 \
  "segment 1 \(\+X up\) \[100, 700\) and segment 2 \(\+Y up\) \[150, 650\) overlap in samples \[150, 650\)" -- \
  "$IMUCAL" calibrate --input demo.csv --input-gravity 16384 --segments 100:700,150:650,200:600 \
  --bias 573,-344,770
# --- end of issue 14 (methods)

# --- issue 18: calibrate without --method says what it does
expect "no --method: a note names gram-schmidt, the default, and the other methods" 0 \
  "note: no --method given: calibrating with gram-schmidt, the default \(the three-pose table method.*--method six-position" -- \
  "$IMUCAL" calibrate --input demo.csv --input-gravity 16384
"$IMUCAL" calibrate --input demo.csv --input-gravity 16384 --json > nomethod.json 2> nomethod.err
check "no --method --json: method gram-schmidt, method_source default" nomethod.json "
assert d['method'] == 'gram-schmidt' and d['method_source'] == 'default', (d['method'], d.get('method_source'))"
grep -q "note: no --method given" nomethod.err && ok "  ... and the note on stderr with --json" || bad "  ... and the note on stderr with --json"
"$IMUCAL" calibrate --method gram-schmidt --input demo.csv --input-gravity 16384 --json > gsmethod.json 2> gsmethod.err
check "--method gram-schmidt --json: method_source --method, the same calibration" gsmethod.json "
n = json.load(open('nomethod.json'))
assert d['method_source'] == '--method', d.get('method_source')
assert d['matrix'] == n['matrix'] and d['bias'] == n['bias']"
grep -q "no --method" gsmethod.err && bad "  ... and no note when --method is given" || ok "  ... and no note when --method is given"
"$IMUCAL" calibrate --method six-position --input six.csv --input-gravity 16384 --json > sixmethod.json 2> /dev/null
check "--method six-position --json: method_source --method" sixmethod.json "
assert d['method'] == 'six-position' and d['method_source'] == '--method', d.get('method_source')"
expect "no --method on six poses: the error says gram-schmidt was the default and names six-position" 1 \
  "need the 3 poses .* \(no --method was given, so calibrate used gram-schmidt, the default .*--method six-position \(six faces\)" -- \
  "$IMUCAL" calibrate --input six.csv --input-gravity 16384
expect "no --method with a ferraris option: which --method to add" 2 \
  "--sections goes with --method ferraris; without --method, imucal calibrate uses gram-schmidt: give --method ferraris" -- \
  "$IMUCAL" calibrate --input six.csv --sections s.json
expect "no --method with an option of two methods: both named" 2 \
  "--gyro-unit goes with --method ferraris or multi-position; without --method" -- \
  "$IMUCAL" calibrate --input six.csv --gyro-unit deg/s
expect "--method given: the option's error stays as it was" 2 \
  "--gyro-unit does nothing with --method six-position \(only ferraris, multi-position use it\)" -- \
  "$IMUCAL" calibrate --method six-position --input six.csv --gyro-unit deg/s
expect "--help says what happens without --method" 0 \
  "not given: gram-schmidt, said in a note on standard error.*\[default: gram-schmidt\]" -- \
  "$IMUCAL" calibrate --help

cli_test_finish
