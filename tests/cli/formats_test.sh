#!/usr/bin/env bash
# End-to-end checks of `imucal export` and `imucal import` on a calibration of a
# simulated sensor (`imucal simulate --procedure ferraris`, `calibrate --method
# ferraris`: accelerometer in g, gyroscope in rad/s with a g-sensitivity):
#  - imu_tk both ways: the file re-read is the same calibration bit for bit
#    (import of an export of an imported file gives the identical file);
#  - imucal's (Python) JSON both ways (to rounding), and the shared example
#    file when IMUCAL_DATA_DIR is set;
#  - a Magneto .lis into the magnetometer block of an existing file;
#  - the C header compiled as strict C99 (-std=c99 -Wall -Wextra -Werror
#    -pedantic) by a tiny C program applying it, compared with `imucal apply`;
#    the same for Fusion's constants against Fusion's types and models;
#  - Kalibr's imu.yaml from the noise stored by `imucal noise --calibration`,
#    the same as `imucal noise --yaml` of that record;
#  - bad command lines and files (exit 2 / 1, file:line:column), outputs never
#    over an input.
# Usage: formats_test.sh /path/to/imucal WORKDIR C_COMPILER TESTS_FORMATS_DIR
set -u
IMUCAL="$1"
WORK="$2"
CC="$3"
SRC="$4"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"
CFLAGS="-std=c99 -Wall -Wextra -Werror -pedantic"

# check NAME PYTHON: runs the snippet; cal(path) loads a JSON file
check() {
  local name="$1" code="$2"
  if python3 -c "import json,sys,math,csv
def cal(p): return json.load(open(p))
$code" 2> py.txt; then ok "$name"; else bad "$name"; sed 's/^/     | /' py.txt | head -8; fi
}

expect "simulate a Ferraris session" 0 "wrote 8800 samples" -- \
  "$IMUCAL" simulate --procedure ferraris --seed 3 --output f.csv --truth truth.json
expect "calibrate it" 0 "saved accelerometer, gyroscope calibration" -- \
  "$IMUCAL" calibrate --method ferraris --input f.csv --gyro-sensitivity 131 -o cal.json

# --- json: the file itself, normalised
expect "export json" 0 "exported cal.json as json to norm.json" -- \
  "$IMUCAL" export --calibration cal.json --format json -o norm.json
cmp -s cal.json norm.json && ok "json export of a file the library wrote is the same text" ||
  bad "json export of a file the library wrote is the same text"

# --- imu_tk
expect "imu_tk needs --block with two blocks" 1 "choose the block with --block accelerometer or --block gyroscope" -- \
  "$IMUCAL" export --calibration cal.json --format imu_tk -o x.calib
expect "export imu_tk accelerometer" 0 "exported cal.json as imu_tk to acc.calib" -- \
  "$IMUCAL" export --calibration cal.json --format imu_tk --block accelerometer -o acc.calib
expect "export imu_tk gyroscope: g-sensitivity left out" 0 "warning: the gyroscope's g-sensitivity is left out" -- \
  "$IMUCAL" export --calibration cal.json --format imu_tk --block gyroscope -o gyro.calib
check "imu_tk file: T unit diagonal, K = diag(S), b as a column, 17 digits" "
rows = [l.split() for l in open('acc.calib').read().split('\n')]
assert [len(r) for r in rows] == [3, 3, 3, 0, 3, 3, 3, 0, 1, 1, 1, 0, 0], rows
assert all(rows[i][i] == '1' for i in range(3)), rows
S = cal('cal.json')['accelerometer']['matrix']
assert all(float(rows[4 + i][i]) == S[i][i] for i in range(3)), (rows, S)
b = cal('cal.json')['accelerometer']['bias']
assert [float(rows[8 + i][0]) for i in range(3)] == b, (rows, b)"
expect "import --format imu_tk needs --block" 2 "needs --block accelerometer or --block gyroscope" -- \
  "$IMUCAL" import --format imu_tk --input acc.calib -o tk.json
expect "import imu_tk accelerometer" 0 "saved accelerometer calibration to tk.json" -- \
  "$IMUCAL" import --format imu_tk --input acc.calib --block accelerometer --gravity 1 -o tk.json
expect "import imu_tk gyroscope into the same file" 0 "updated gyroscope block of tk.json; kept accelerometer" -- \
  "$IMUCAL" import --format imu_tk --input gyro.calib --block gyroscope -o tk.json
check "imported S within one ulp of the original, b bit for bit" "
a, b = cal('tk.json'), cal('cal.json')
for blk in ('accelerometer', 'gyroscope'):
    A, B = a[blk]['matrix'], b[blk]['matrix']
    assert max(abs(A[i][j] - B[i][j]) / abs(B[i][j]) for i in range(3) for j in range(3) if B[i][j]) <= 2.3e-16, blk
    assert a[blk]['bias'] == b[blk]['bias'], blk
    assert a[blk]['method'] == 'imu_tk'
assert a['accelerometer']['gravity'] == 1.0"
"$IMUCAL" export --calibration tk.json --format imu_tk --block accelerometer -o acc2.calib > /dev/null &&
  "$IMUCAL" export --calibration tk.json --format imu_tk --block gyroscope -o gyro2.calib > /dev/null &&
  "$IMUCAL" import --format imu_tk --input acc2.calib --block accelerometer --gravity 1 -o tk2.json > /dev/null &&
  "$IMUCAL" import --format imu_tk --input gyro2.calib --block gyroscope -o tk2.json > /dev/null
cmp -s tk.json tk2.json && ok "imu_tk round trip: the re-imported file is identical" ||
  bad "imu_tk round trip: the re-imported file is identical"
printf '1 0 0\n0 1 0\n0 0 1\n\n2 0 0\n0 2\n' > cut.calib
expect "truncated imu_tk file: file:line:column" 1 "--input: cut.calib:6:4: expected 3 numbers in row 2 of the scale matrix K" -- \
  "$IMUCAL" import --format imu_tk --input cut.calib --block gyroscope -o cut.json
[ ! -e cut.json ] && ok "nothing written on a bad input" || bad "nothing written on a bad input"
printf '1 0 0\n0 1 0\n0 0 1\n\n2 0 0\n0 2 0\n0 0 2\n\n1\n' > short.calib
expect "imu_tk file without the whole bias" 1 "short.calib:10:1: truncated: expected row 2 of the bias vector b" -- \
  "$IMUCAL" import --format imu_tk --input short.calib --block gyroscope -o short.json
cp acc.calib same.calib
expect "import never writes over its input" 1 "is the same file as --input" -- \
  "$IMUCAL" import --format imu_tk --input same.calib --block accelerometer -o same.calib
cmp -s acc.calib same.calib && ok "the input is untouched" || bad "the input is untouched"
cp cal.json keep.json
expect "export never writes over its input" 1 "is the same file as --calibration" -- \
  "$IMUCAL" export --calibration keep.json --format json -o keep.json
cmp -s cal.json keep.json && ok "the calibration is untouched" || bad "the calibration is untouched"
echo "precious" > notes.json
expect "import refuses an existing non-calibration --output" 1 "exists and is not a calibration file" -- \
  "$IMUCAL" import --format imu_tk --input acc.calib --block accelerometer -o notes.json
grep -q precious notes.json && ok "notes.json kept" || bad "notes.json kept"

# --- imucal (Python) JSON
expect "export imucal-json" 0 "exported cal.json as imucal-json to py.json" -- \
  "$IMUCAL" export --calibration cal.json --format imucal-json -o py.json
check "imucal's keys, version and units" "
d = cal('py.json')
assert list(d) == ['acc_unit', 'gyr_unit', 'from_acc_unit', 'from_gyr_unit', 'comment', 'K_a', 'R_a', 'b_a',
                   'K_g', 'R_g', 'K_ga', 'b_g', 'cal_type', '_format_version'], list(d)
assert d['_format_version'] == '2.0' and d['cal_type'] == 'Ferraris'
assert d['acc_unit'] == 'g' and d['gyr_unit'] == 'rad/s' and d['from_acc_unit'] == 'raw', d
assert all(abs(sum(x * x for x in r) - 1) < 1e-12 for r in d['R_a'] + d['R_g'])
assert all(len(m) == 3 and all(len(r) == 3 for r in m) for m in (d['K_a'], d['R_a'], d['K_g'], d['R_g'], d['K_ga']))"
expect "import imucal-json" 0 "saved accelerometer, gyroscope calibration to pyback.json" -- \
  "$IMUCAL" import --format imucal-json --input py.json --gravity 1 -o pyback.json
check "imucal JSON round trip to rounding (S, b, g-sensitivity, units)" "
a, b = cal('pyback.json'), cal('cal.json')
for blk in ('accelerometer', 'gyroscope'):
    A, B = a[blk]['matrix'], b[blk]['matrix']
    assert max(abs(A[i][j] - B[i][j]) for i in range(3) for j in range(3)) <= 1e-13 * max(abs(x) for r in B for x in r), blk
    assert max(abs(x - y) for x, y in zip(a[blk]['bias'], b[blk]['bias'])) <= 1e-12, blk
    assert a[blk]['units'] == b[blk]['units'], blk
G, H = a['gyroscope']['g_sensitivity'], b['gyroscope']['g_sensitivity']
assert G == H"
"$IMUCAL" import --format imu_tk --input acc.calib --block accelerometer -o acc_only.json > /dev/null 2>&1
expect "imucal-json needs both blocks" 1 "imucal's calibration JSON holds an accelerometer and a gyroscope calibration together; the file has no gyroscope block" -- \
  "$IMUCAL" export --calibration acc_only.json --format imucal-json -o x.json
printf '{"K_a": [[1, 0, 0], [0, 1, 0]], "cal_type": "Ferraris", "_format_version": "2.0"}\n' > badpy.json
expect "imucal-json: a wrong matrix size, file:line:column" 1 "badpy.json:1:9: K_a: expected 3 rows, found 2" -- \
  "$IMUCAL" import --format imucal-json --input badpy.json -o x.json
DATA="${IMUCAL_DATA_DIR:-}"
if [ -n "$DATA" ] && [ -f "$DATA/imucal_ferraris/example_cal.json" ]; then
  expect "import imucal's example_cal.json" 0 "saved accelerometer, gyroscope calibration" -- \
    "$IMUCAL" import --format imucal-json --input "$DATA/imucal_ferraris/example_cal.json" -o example.json
  expect "import imucal's legacy file (warned)" 0 "legacy \(before 2.0\) format" -- \
    "$IMUCAL" import --format imucal-json --input "$DATA/imucal_ferraris/legacy_calibration_pre_2.0.json" -o legacy.json
  expect "import a Magneto .lis of the shared data" 0 "saved magnetometer calibration" -- \
    "$IMUCAL" import --format magneto --input "$DATA/icm20948_magneto/cal_mag_1.lis" -o shared_mag.json
else
  echo "skip shared imucal and Magneto files: set IMUCAL_DATA_DIR to the shared/data folder"
fi

# --- Magneto
cat > mag.lis <<'LIS'
Magneto 1.4 4/24/2020
Combined bias vector B:
  100.50   -20.25    30.00

Correction matrix Ainv, using Hm=   400.0:
  0.95000   0.01000  -0.02000
  0.01000   1.05000   0.00500
 -0.02000   0.00500   1.00000

Where Hcalc = Ainv*(H-B)
LIS
cp cal.json full.json
expect "import magneto into the magnetometer block" 0 "updated magnetometer block of full.json; kept accelerometer, gyroscope" -- \
  "$IMUCAL" import --format magneto --input mag.lis -o full.json
check "magnetometer block: S = Ainv, b = B, gravity = Hm" "
m = cal('full.json')['magnetometer']
assert m['matrix'] == [[0.95, 0.01, -0.02], [0.01, 1.05, 0.005], [-0.02, 0.005, 1.0]], m
assert m['bias'] == [100.5, -20.25, 30.0] and m['gravity'] == 400.0 and m['method'] == 'magneto', m"
"$IMUCAL" import --format magneto --input mag.lis -o magonly.json > /dev/null 2>&1
expect "imu_tk of a file with only a magnetometer: say --block" 1 "with --block magnetometer to write it in imu_tk's form" -- \
  "$IMUCAL" export --calibration magonly.json --format imu_tk -o m.calib
expect "imu_tk of the magnetometer with --block" 0 "exported magonly.json as imu_tk to m.calib" -- \
  "$IMUCAL" export --calibration magonly.json --format imu_tk --block magnetometer -o m.calib
sed 's/1.05000   0.00500/1.05000/' mag.lis > badmag.lis
expect "magneto: a short row, file:line:column" 1 "badmag.lis:7:20: expected 3 numbers in row 2 of the correction matrix Ainv, found 2" -- \
  "$IMUCAL" import --format magneto --input badmag.lis -o x.json
expect "magneto: not Magneto's output" 1 "acc.calib:1:1: no \"Combined bias vector B\" line" -- \
  "$IMUCAL" import --format magneto --input acc.calib -o x.json

# --- C header: compiled as strict C99 and applied, against `imucal apply`
expect "export c-header" 0 "exported full.json as c-header to imucal_calibration.h" -- \
  "$IMUCAL" export --calibration full.json --format c-header -o imucal_calibration.h
# compiles NAME ARGS...: the C compiler succeeds without a diagnostic
compiles() {
  local name="$1"
  shift
  if "$CC" $CFLAGS "$@" > out.txt 2>&1 && [ ! -s out.txt ]; then ok "$name"; else bad "$name"; fi
}
compiles "the header compiles as C99 with -Wall -Wextra -Werror -pedantic" \
  -I. -o c_header_check "$SRC/c_header_check.c"
./c_header_check < f.csv > c_out.csv && ok "the C program runs" || bad "the C program runs"
"$IMUCAL" apply --calibration cal.json --input f.csv --output ref.csv --no-progress > /dev/null 2>&1
check "C header == library (accel, gyro with g-sensitivity, mag) to float precision" "
ref = list(csv.DictReader(open('ref.csv')))
# apply names the calibrated columns with their unit (ax_g, gx_rads, mx_uT): by axis here
ref = [{k.split('_')[0].split(' ')[0]: v for k, v in r.items()} for r in ref]
got = list(csv.DictReader(open('c_out.csv')))
assert len(ref) == len(got) == 8800, (len(ref), len(got))
m = cal('full.json')['magnetometer']
worst = {}
for r, g in zip(ref, got):
    for ch in ('ax', 'ay', 'az', 'gx', 'gy', 'gz'):
        d = abs(float(g[ch]) - float(r[ch])) / (1 + abs(float(r[ch])))
        worst[ch] = max(worst.get(ch, 0), d)
        if ch[0] == 'a':
            worst[ch + 'd'] = max(worst.get(ch + 'd', 0), abs(float(g[ch + '_direct']) - float(r[ch])) / (1 + abs(float(r[ch]))))
for g, row in zip(got[:200], list(csv.DictReader(open('f.csv')))[:200]):
    raw = [float(row[c]) - m['bias'][i] for i, c in enumerate(('ax', 'ay', 'az'))]
    want = [sum(m['matrix'][i][j] * raw[j] for j in range(3)) for i in range(3)]
    for i, c in enumerate(('mx', 'my', 'mz')):
        worst['m'] = max(worst.get('m', 0), abs(float(g[c]) - want[i]) / (1 + abs(want[i])))
print(worst)
assert max(worst.values()) < 2e-5, worst"

# --- Fusion: its constants compiled against Fusion's types and applied with its models
expect "export fusion: the g-sensitivity and rad/s are warned about" 0 "g-sensitivity is left out: Fusion.*|rad/s; Fusion's AHRS takes deg/s" -- \
  "$IMUCAL" export --calibration cal.json --format fusion -o fusion_gs.inc
grep -q "g-sensitivity is left out" out.txt && grep -q "Fusion's AHRS takes deg/s" out.txt &&
  ok "both warnings" || bad "both warnings"
grep -q "gyroscope: raw -> rad/s" fusion_gs.inc && ok "units in the comments" || bad "units in the comments"
# the imu_tk import of the same calibration has no g-sensitivity: Fusion's model holds it whole
expect "export fusion" 0 "exported tk.json as fusion to fusion_calibration.inc" -- \
  "$IMUCAL" export --calibration tk.json --format fusion -o fusion_calibration.inc
compiles "Fusion's constants compile as C99 against Fusion's types" \
  -I. -I"$SRC" -o fusion_check "$SRC/fusion_check.c"
./fusion_check < f.csv > fusion_out.csv && ok "the Fusion program runs" || bad "the Fusion program runs"
"$IMUCAL" apply --calibration tk.json --input f.csv --output ref_tk.csv --no-progress > /dev/null 2>&1
check "Fusion's model with the exported constants == library" "
ref = list(csv.DictReader(open('ref_tk.csv')))
# apply names the calibrated columns with their unit (ax_g, gx_rads, mx_uT): by axis here
ref = [{k.split('_')[0].split(' ')[0]: v for k, v in r.items()} for r in ref]
got = list(csv.DictReader(open('fusion_out.csv')))
assert len(ref) == len(got) == 8800
w = max(abs(float(g[c]) - float(r[c])) / (1 + abs(float(r[c]))) for r, g in zip(ref, got) for c in ('ax', 'ay', 'az', 'gx', 'gy', 'gz'))
print(w)
assert w < 2e-5, w"

# --- Kalibr: from the noise model stored in the file
expect "kalibr without a noise model: a clear error" 1 "the gyroscope block has no noise model" -- \
  "$IMUCAL" export --calibration cal.json --format kalibr -o imu.yaml
"$IMUCAL" simulate --procedure still --sensor ideal --duration-s 1200 -o still.csv \
  --noise ax:1e-4:4e-5:0 --noise ay:2e-4:8e-5:0 --noise az:3e-4:1.2e-4:1 \
  --noise gx:0.01:0.004:0.1 --noise gy:0.02:0.008:-0.2 --noise gz:0.03:0.012:0.05 > /dev/null ||
  bad "simulate a still record"
cp cal.json noisy.json
expect "noise stored in the calibration, and its yaml" 0 "noise: updated" -- \
  "$IMUCAL" noise --input still.csv --gyro-unit dps --accel-unit g --calibration noisy.json --yaml direct.yaml --rostopic /imu/data
expect "export kalibr" 0 "exported noisy.json as kalibr to imu.yaml" -- \
  "$IMUCAL" export --calibration noisy.json --format kalibr --rostopic /imu/data -o imu.yaml
cmp -s imu.yaml direct.yaml && ok "the same imu.yaml as imucal noise --yaml" || bad "the same imu.yaml as imucal noise --yaml"
check "kalibr keys in SI" "
y = dict(l.split('#')[0].split(': ', 1) for l in open('imu.yaml') if ': ' in l and not l.startswith('#'))
for k in ('accelerometer_noise_density', 'accelerometer_random_walk', 'gyroscope_noise_density', 'gyroscope_random_walk', 'update_rate'):
    assert k in y, (k, y)
assert abs(float(y['gyroscope_noise_density']) / (0.03 * math.pi / 180) - 1) < 0.1, y
assert abs(float(y['accelerometer_noise_density']) / (3e-4 * 9.80665) - 1) < 0.1, y
assert y['rostopic'].strip() == '/imu/data' and float(y['update_rate']) == 100"

# --- usage errors
expect "an unknown format" 2 "--format" -- \
  "$IMUCAL" export --calibration cal.json --format matlab
expect "--block with a format that holds every block" 2 "--block chooses the triad of --format imu_tk" -- \
  "$IMUCAL" export --calibration cal.json --format fusion --block gyroscope
expect "--rostopic without kalibr" 2 "--rostopic and --random-walk-bound are for --format kalibr" -- \
  "$IMUCAL" export --calibration cal.json --format json --rostopic /x
expect "a missing calibration file" 1 "--calibration: cannot open 'nope.json'" -- \
  "$IMUCAL" export --calibration nope.json --format json
expect "a bad include guard" 2 "--guard: the include guard \"1X\" is not a C identifier" -- \
  "$IMUCAL" export --calibration cal.json --format c-header --guard 1X
expect "export to standard output" 0 "static const float IMUCAL_ACCEL_S\[3\]\[3\]" -- \
  "$IMUCAL" export --calibration cal.json --format c-header

cli_test_finish
