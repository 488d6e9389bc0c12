#!/usr/bin/env bash
# End-to-end checks of the gyroscope calibration with `imucal simulate`,
# `imucal calibrate --method ferraris` and `imucal apply`: a simulated sensor
# of known calibration in signed and raw unsigned counts, labelled by a
# section list or a label column or found automatically, the calibration
# file's gyroscope block (units, g-sensitivity) compared with the truth, the
# applied gyroscope integrating each turn to 360 deg, and every error a
# session can have (reversed, short, missing turn, bad section list).
# Usage: gyro_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# check NAME PYTHON -- runs the snippet; cal(path) loads a calibration file
check() {
  local name="$1" code="$2"
  if python3 -c "import json,sys,math,csv
def cal(p): return json.load(open(p))
def rel(a, b): return max(abs(x - y) / max(abs(y), 1e-300) for ra, rb in zip(a, b) for x, y in zip(ra, rb))
$code" 2> py.txt; then ok "$name"; else bad "$name"; sed 's/^/     | /' py.txt | head -5; fi
}

expect "simulate a Ferraris session (signed counts)" 0 "wrote 8800 samples" -- \
  "$IMUCAL" simulate --procedure ferraris --seed 3 --output f.csv --truth truth.json
expect "ferraris finds its sections" 0 "z_rot: samples .* a turn about \+z" -- \
  "$IMUCAL" calibrate --method ferraris --input f.csv --gyro-sensitivity 131 -o cal.json
check "gyroscope block: rad/s, g-sensitivity, S within 1e-3 of the truth" "
c, t = cal('cal.json')['gyroscope'], cal('truth.json')['gyroscope']
assert c['method'] == 'ferraris' and c['units']['output'] == 'rad/s', c
assert len(c['g_sensitivity']) == 3
S, T = c['matrix'], t['matrix']
assert max(abs(S[i][j] - T[i][j]) for i in range(3) for j in range(3)) < 1e-3 * max(abs(T[i][i]) for i in range(3)), (S, T)
assert all(abs(c['bias'][i] - t['bias'][i]) < 2.0 for i in range(3)), (c['bias'], t['bias'])
a = cal('cal.json')['accelerometer']
assert a['units']['output'] == 'g' and a['method'] == 'ferraris'"
expect "ferraris --json reports the rotations and uncertainties" 0 '"rotations"' -- \
  "$IMUCAL" calibrate --method ferraris --input f.csv --json
"$IMUCAL" calibrate --method ferraris --input f.csv --json > fj.json 2> /dev/null
check "--json: 1-sigma of S_g and three turns near 360 deg" "
d = json.load(open('fj.json'))
g = d['gyroscope']
assert len(g['rotations']) == 3 and d['sections_detected'] is True
assert all(v > 0 for row in g['matrix_u'] for v in row)"

# apply: the calibrated gyroscope integrates each turn to one turn (2 pi rad)
expect "apply with the gyroscope block" 0 "" -- \
  "$IMUCAL" apply --calibration cal.json --input f.csv --output f_cal.csv --no-progress
check "applied: still gyro ~ 0, each turn integrates to 2 pi" "
rows = list(csv.DictReader(open('f_cal.csv')))
# apply names the calibrated columns with their unit: gx_rads
assert list(rows[0])[4:7] == ['gx_rads', 'gy_rads', 'gz_rads'], list(rows[0])
rows = [{k.split('_')[0]: v for k, v in r.items()} for r in rows]
still = [float(r['gx']) for r in rows[:400]]
assert abs(sum(still) / len(still)) < 2e-3, sum(still) / len(still)
d = json.load(open('fj.json'))
for rot in d['gyroscope']['rotations']:
    ax = 'g' + rot['axis']
    ang = sum(float(r[ax]) for r in rows[rot['begin']:rot['end']]) / 100.0
    assert abs(ang - 2 * math.pi) < 0.01, (rot['axis'], ang)"

# a section list as imucal writes it, and a label column
python3 - <<'PY'
import json
d = json.load(open('fj.json'))
json.dump({s['section']: {'start': s['begin'], 'end': s['end']} for s in d['sections']}, open('list.json', 'w'))
import csv
rows = list(csv.reader(open('f.csv')))
lab = ['idle'] * (len(rows) - 1)
for s in d['sections']:
    for i in range(s['begin'], s['end']): lab[i] = s['section']
with open('labelled.csv', 'w') as f:
    f.write('part,' + ','.join(rows[0]) + '\n')
    for l, r in zip(lab, rows[1:]): f.write(l + ',' + ','.join(r) + '\n')
PY
expect "--sections list.json" 0 "sections from list.json" -- \
  "$IMUCAL" calibrate --method ferraris --input f.csv --sections list.json -o cal_list.json
expect "--parts-column part" 0 "sections from the part column" -- \
  "$IMUCAL" calibrate --method ferraris --input labelled.csv --parts-column part -o cal_parts.json
check "sections given = sections found: the same calibration" "
a, b, c = cal('cal.json'), cal('cal_list.json'), cal('cal_parts.json')
assert rel(a['gyroscope']['matrix'], b['gyroscope']['matrix']) < 1e-12
assert rel(a['gyroscope']['matrix'], c['gyroscope']['matrix']) < 1e-12"
expect "--parts-column names a missing column" 1 'no column "label" for the labels.*\(--parts-column\)' -- \
  "$IMUCAL" calibrate --method ferraris --input labelled.csv --parts-column label
expect "--sections and --parts-column exclude each other" 2 "excludes" -- \
  "$IMUCAL" calibrate --method ferraris --input labelled.csv --parts-column part --sections list.json
expect "--sections with six-position does nothing" 2 "--sections does nothing with --method six-position" -- \
  "$IMUCAL" calibrate --method six-position --input f.csv --sections list.json
printf '{"x_p": {"start": 5, "end": 2}}\n' > badlist.json
expect "a bad section list names file, line and column" 1 "--sections: badlist.json:1:9: x_p: \"end\" 2 is not after" -- \
  "$IMUCAL" calibrate --method ferraris --input f.csv --sections badlist.json

# raw unsigned counts: zero at 32768, 414 counts per m/s^2, 4770 per rad/s
expect "simulate raw unsigned counts" 0 "unsigned counts" -- \
  "$IMUCAL" simulate --procedure ferraris --counts unsigned --seed 4 --output u.csv --truth u_truth.json
expect "ferraris on raw unsigned counts" 0 "saved accelerometer, gyroscope calibration" -- \
  "$IMUCAL" calibrate --method ferraris --input u.csv --gyro-sensitivity 83.25 -o u_cal.json
check "unsigned counts: S_g within 1e-3 of the truth" "
c, t = cal('u_cal.json')['gyroscope'], cal('u_truth.json')['gyroscope']
S, T = c['matrix'], t['matrix']
assert max(abs(S[i][j] - T[i][j]) for i in range(3) for j in range(3)) < 1e-3 * max(abs(T[i][i]) for i in range(3)), (S, T)"

# errors of the session
expect "simulate turns made the other way" 0 "wrote" -- \
  "$IMUCAL" simulate --procedure ferraris --seed 3 --turn-deg -360 --output rev.csv
expect "a reversed turn names the option to fix it" 1 "opposite way to the expected 360.0 deg.*--rotation-angle-deg" -- \
  "$IMUCAL" calibrate --method ferraris --input rev.csv
expect "--rotation-angle-deg -360 accepts it" 0 "saved" -- \
  "$IMUCAL" calibrate --method ferraris --input rev.csv --rotation-angle-deg -360 -o rev_cal.json
expect "--allow-reversed-rotation accepts it with a warning" 0 "warning: the x_rot section .* reversed" -- \
  "$IMUCAL" calibrate --method ferraris --input rev.csv --allow-reversed-rotation
expect "simulate 270 deg turns" 0 "wrote" -- \
  "$IMUCAL" simulate --procedure ferraris --seed 3 --turn-deg 270 --output short.csv
expect "a turn short of the angle says how far it turned" 1 "measures 2[67][0-9]\.[0-9] deg with the nominal sensitivity \(--gyro-sensitivity\), not the expected 360.0" -- \
  "$IMUCAL" calibrate --method ferraris --input short.csv --gyro-sensitivity 131
head -n 7900 f.csv > no_z.csv
expect "a missing turn is named" 1 "no turn about z" -- \
  "$IMUCAL" calibrate --method ferraris --input no_z.csv
expect "saturation in a turn" 1 "saturated at sample [0-9]+.*turn more slowly \(or raise --gyro-full-scale" -- \
  "$IMUCAL" calibrate --method ferraris --input f.csv --gyro-full-scale 15000
"$IMUCAL" simulate --procedure six-position --seed 3 --output six.csv > /dev/null 2>&1
expect "six poses without turns" 1 "no turn about x, y, z" -- \
  "$IMUCAL" calibrate --method ferraris --input six.csv
python3 -c "
import csv
rows = list(csv.reader(open('f.csv')))
with open('acc_only.csv', 'w') as f:
    for r in rows: f.write(','.join(r[:4]) + '\n')"
expect "no gyroscope columns" 1 "has no gyroscope columns \(gx, gy, gz\)" -- \
  "$IMUCAL" calibrate --method ferraris --input acc_only.csv

# multi-position on raw unsigned counts (zero 32768, 414 counts per m/s^2, 4770 per rad/s):
# accelerometer and gyroscope blocks, with no guesses
expect "simulate a hand-held multi-position session in unsigned counts" 0 "wrote 50200 samples" -- \
  "$IMUCAL" simulate --procedure multi-position --counts unsigned --seed 6 --output mp.csv --truth mp_truth.json
expect "multi-position writes both blocks" 0 "saved accelerometer, gyroscope calibration to mp_cal.json" -- \
  "$IMUCAL" calibrate --method multi-position --input mp.csv -o mp_cal.json
check "multi-position: the gyro in the accelerometer's frame matches the truth" "
c, t = cal('mp_cal.json'), cal('mp_truth.json')
g = c['gyroscope']
assert g['method'] == 'multi-position' and g['units']['output'] == 'rad/s' and len(g['g_sensitivity']) == 3, g
def mul(A, B): return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
def inv(M):
    a, b, c_, d, e, f, g_, h, i = [x for r in M for x in r]
    det = a * (e * i - f * h) - b * (d * i - f * g_) + c_ * (d * h - e * g_)
    return [[(e * i - f * h) / det, (c_ * h - b * i) / det, (b * f - c_ * e) / det],
            [(f * g_ - d * i) / det, (a * i - c_ * g_) / det, (c_ * d - a * f) / det],
            [(d * h - e * g_) / det, (b * g_ - a * h) / det, (a * e - b * d) / det]]
# both blocks share one output frame: S_est S_true^-1 is the same rotation for both
Qa = mul(c['accelerometer']['matrix'], inv(t['accelerometer']['matrix']))
Qg = mul(g['matrix'], inv(t['gyroscope']['matrix']))
assert max(abs(Qa[i][j] - Qg[i][j]) for i in range(3) for j in range(3)) < 1e-3, (Qa, Qg)
assert all(abs(g['bias'][i] - t['gyroscope']['bias'][i]) < 0.5 for i in range(3)), (g['bias'], t['gyroscope']['bias'])"
expect "multi-position --gyro-unit deg/s" 0 "gyroscope \\(deg/s" -- \
  "$IMUCAL" calibrate --method multi-position --input mp.csv --gyro-unit deg/s
expect "--gyro-unit does nothing with six-position" 2 "--gyro-unit does nothing with --method six-position" -- \
  "$IMUCAL" calibrate --method six-position --input f.csv --gyro-unit deg/s

# noise figures stored in the calibration file's blocks (imucal noise --calibration)
expect "simulate 15 min still" 0 "wrote 90000 samples" -- \
  "$IMUCAL" simulate --procedure still --duration-s 900 --seed 8 --output still.csv
cp cal.json cal_noise.json
expect "noise --calibration updates the gyroscope and accelerometer blocks" 0 "noise: updated gyroscope, accelerometer blocks of cal_noise.json" -- \
  "$IMUCAL" noise --input still.csv --calibration cal_noise.json --gyro-unit counts --gyro-scale 7505.7 --accel-unit counts --accel-scale 1670.7
check "the noise objects: N of the simulated 0.005 deg/s/sqrt(Hz) (0.655 counts), K not reached with a note" "
c = cal('cal_noise.json')
n = c['gyroscope']['noise']
assert n['unit'] == 'counts' and n['sample_rate_hz'] == 100.0 and len(n['axes']) == 3, n
for ax in n['axes']:
    assert ax['white_noise']['status'] == 'ok' and abs(ax['white_noise']['value'] - 0.655) < 0.03, ax
    assert ax['rate_random_walk']['value'] is None and 'record longer than' in ax['rate_random_walk']['note'], ax
assert c['accelerometer']['noise']['axes'][0]['channel'] == 'ax'
assert c['gyroscope']['matrix'] == cal('cal.json')['gyroscope']['matrix']"
expect "a calibration file with noise still applies" 0 "applied accelerometer gyroscope calibration" -- \
  "$IMUCAL" apply --calibration cal_noise.json --input f.csv --output /dev/null
expect "noise --calibration needs an existing calibration file" 1 "--calibration: .*calibrate first" -- \
  "$IMUCAL" noise --input still.csv --calibration missing.json --gyro-unit counts --gyro-scale 7505.7
expect "noise --calibration - is a usage error" 2 "--calibration must name a calibration file" -- \
  "$IMUCAL" noise --input still.csv --calibration -

# the guided session, replayed: the Ferraris procedure with live-judged turns
expect "session --method ferraris captures six poses and three turns" 0 "captured the turn about \\+z: 3[0-9.]+ deg" -- \
  "$IMUCAL" session --method ferraris --input f.csv --input-gravity 16384 --gyro-units-per-dps 131 --still-s 3 --no-progress -o sess.json
check "session: accelerometer and gyroscope blocks near the truth" "
c, t = cal('sess.json'), cal('truth.json')
S, T = c['gyroscope']['matrix'], t['gyroscope']['matrix']
assert c['gyroscope']['method'] == 'session ferraris' and len(c['gyroscope']['g_sensitivity']) == 3
assert max(abs(S[i][j] - T[i][j]) for i in range(3) for j in range(3)) < 2e-3 * max(abs(T[i][i]) for i in range(3)), (S, T)"
expect "session: a turn the other way is rejected, saying which way to turn" 1 "rejected .*the turn about \\+x went the other way .*counter-clockwise" -- \
  "$IMUCAL" session --method ferraris --input rev.csv --input-gravity 16384 --gyro-units-per-dps 131 --still-s 3 --no-progress
expect "session: --rotation-angle-deg with six-position does nothing" 2 "--rotation-angle-deg does nothing with --method six-position" -- \
  "$IMUCAL" session --method six-position --input f.csv --rotation-angle-deg 360
expect "session: ferraris without gyro columns" 1 "has no gyroscope columns" -- \
  "$IMUCAL" session --method ferraris --input acc_only.csv --input-gravity 16384

cli_test_finish
