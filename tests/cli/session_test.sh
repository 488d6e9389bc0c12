#!/usr/bin/env bash
# End-to-end checks of `imucal session`: recordings of the simulator
# (`imucal simulate`: a sensor with known scale, misalignment and bias, noise,
# smooth moves between the poses; a repeated pose, a wrong pose, a jolt),
# replayed through the guided session.
# Usage: session_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# --- the recordings come from the project's simulator (`imucal simulate --procedure
# sequence`): one MPU-6050-like sensor (scale, misalignment and bias of the
# simulator's seed 1, its true calibration in *_truth.json), noise, smooth 2 s
# moves between the poses. A pose is --pose UP:SECONDS with UP an axis (+x) or
# a direction (x,y,z).
# sim FILE LSB_PER_G POSE...: the accelerometer in g (LSB_PER_G 1) or in counts
# (16384), the gyroscope in deg/s (awk divides the simulator's counts by the
# nominal 16384 per g and 131 per deg/s, as a logger set to g and deg/s does).
sim() {
  local out="$1" lsb="$2" base="${1%.csv}"
  shift 2
  local poses=()
  for p in "$@"; do poses+=(--pose "$p"); done
  "$IMUCAL" simulate --procedure sequence --truth "${base}_truth.json" -o "${base}_counts.csv" \
    "${poses[@]}" > /dev/null || return 1
  awk -F, -v OFS=, -v CONVFMT=%.17g -v a="$lsb" 'NR > 1 {
    for (i = 2; i <= 4; ++i) $i = $i / 16384 * a
    for (i = 5; i <= 7; ++i) $i = $i / 131 } 1' "${base}_counts.csv" > "$out"
}
# tilt AXIS DEG: the up direction of AXIS (+y) tilted DEG towards the next axis (+y towards +z)
tilt() {
  awk -v s="${1:0:1}" -v i="$(( $(expr index xyz "${1:1:1}") - 1 ))" -v d="$2" 'BEGIN {
    a = d * atan2(0, -1) / 180; v[0] = v[1] = v[2] = 0
    v[i] = (s == "-" ? -1 : 1) * cos(a); v[(i + 1) % 3] = sin(a)
    printf "%.9f,%.9f,%.9f", v[0], v[1], v[2] }'
}
# jolt FILE SAMPLE: a knock of 3 samples from SAMPLE on: 0.3 g along (1, -0.7, 0.5)
# and (40, -25, 30) deg/s.
jolt() {
  awk -F, -v OFS=, -v CONVFMT=%.17g -v k="$2" 'NR >= k + 2 && NR < k + 5 {
    $2 += 0.3; $3 -= 0.21; $4 += 0.15; $5 += 40; $6 -= 25; $7 += 30 } 1' "$1" > "$1.tmp" \
    && mv "$1.tmp" "$1"
}

# six-position in any order: +z, -x, +z again, +y 20 deg off, +y jolted, -y, +x, -z
# (the jolted +y pose starts at sample 3200: 7 + 7 + 5 + 5 s of poses, 4 moves of 2 s)
sim six.csv 1 +z:7 -x:7 +z:5 "$(tilt +y 20)":5 +y:11 -y:7 +x:7 -z:7 && jolt six.csv 3500 \
  && ok "simulator writes the six-position recording" || bad "simulator writes the six-position recording"

expect "six-position session completes and saves" 0 "(saved accelerometer calibration to|updated accelerometer block of) cal.json" -- \
  "$IMUCAL" session --method six-position --input six.csv --output cal.json
[ "$(grep -c 'captured  captured' out.txt)" -eq 6 ] && ok "six poses captured" || bad "six poses captured"
grep -q "no --method given" out.txt && bad "session --method six-position notes no default" \
  || ok "session --method six-position notes no default"
expect "session without --method says it runs six-position and why" 0 \
  "note: no --method given: the session runs six-position, the default" -- \
  "$IMUCAL" session --input six.csv --output cal-default.json
cmp -s cal.json cal-default.json && ok "session without --method calibrates as --method six-position" \
  || bad "session without --method calibrates as --method six-position"
grep -Eq "rejected +pose already captured: \+Z up; wanted \+X up" out.txt \
  && ok "repeated pose rejected as already captured" || bad "repeated pose rejected as already captured"
grep -Eq "rejected +too far from the required direction \((1[5-9]|2[0-4])\.[0-9] deg\): \+Y up" out.txt \
  && ok "tilted pose rejected as too far" || bad "tilted pose rejected as too far"
grep -Eq "rejected +moved during capture of \+Y up" out.txt \
  && ok "jolt rejected as moved during capture" || bad "jolt rejected as moved during capture"
[ "$(grep -c 'rejected ' out.txt)" -eq 3 ] && ok "exactly three rejections" || bad "exactly three rejections"
grep -Eq "^ +[0-9]+\.[0-9]+ s  done +done: six-position" out.txt && ok "done event with time" \
  || bad "done event with time"
grep -q "calibration (six-position)" out.txt && grep -q "poses:" out.txt \
  && ok "prints the final calibration" || bad "prints the final calibration"
python3 - cal.json six_truth.json <<'PY' && ok "saved matrix and bias match the simulated sensor" \
  || bad "saved matrix and bias match the simulated sensor"
import json, sys
c = json.load(open(sys.argv[1]))["accelerometer"]
t = json.load(open(sys.argv[2]))["accelerometer"]  # in counts
S, bias = c["matrix"], c["bias"]
# the true raw-in-g model raw = A f + b: A = (16384 S_true)^-1, b = b_true / 16384
M = [[16384 * x for x in r] for r in t["matrix"]]
det = sum(M[0][j] * (M[1][(j + 1) % 3] * M[2][(j + 2) % 3] - M[1][(j + 2) % 3] * M[2][(j + 1) % 3])
          for j in range(3))
A = [[(M[(j + 1) % 3][(i + 1) % 3] * M[(j + 2) % 3][(i + 2) % 3]
       - M[(j + 1) % 3][(i + 2) % 3] * M[(j + 2) % 3][(i + 1) % 3]) / det for j in range(3)]
     for i in range(3)]
b = [x / 16384 for x in t["bias"]]
P = [[sum(S[i][k] * A[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
err = max(abs(P[i][j] - (i == j)) for i in range(3) for j in range(3))
berr = max(abs(bias[i] - b[i]) for i in range(3))
assert c["method"] == "session six-position", c["method"]
assert err < 1.5e-3 and berr < 1e-3, (err, berr)
PY

expect "--json: one object per line, the result last" 0 '"event":"result"' -- \
  "$IMUCAL" session --method six-position --input six.csv --json --no-progress
python3 - out.txt <<'PY' && ok "--json lines parse; events then result" || bad "--json lines parse; events then result"
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
kinds = [l["event"] for l in lines]
assert kinds[-1] == "result" and kinds[-2] == "done", kinds[-3:]
assert "progress" not in kinds
rej = [l for l in lines if l["event"] == "rejected"]
assert [r["reason"] for r in rej] == ["pose already captured",
                                      "too far from the required direction",
                                      "moved during capture"], rej
assert [l["pose"] for l in lines if l["event"] == "captured"] == [4, 1, 2, 3, 0, 5]
assert all(isinstance(l["t_s"], float) for l in lines[:-1])
assert len(lines[-1]["captures"]) == 6
PY

# counts: the same poses at 16384 LSB/g
sim six_counts.csv 16384 +z:7 -x:7 +y:7 -y:7 +x:7 -z:7
expect "six-position in counts with --input-gravity" 0 "done: six-position" -- \
  "$IMUCAL" session --method six-position --input six_counts.csv --input-gravity 16384 --output cal.csv
[ "$(grep -c , cal.csv)" -eq 4 ] && ok "reference CSV written" || bad "reference CSV written"

# gram-schmidt: +x, -y (wrong pose), +y, +z
sim gs.csv 1 +x:7 -y:5 +y:7 +z:7
expect "gram-schmidt names the wrong pose" 0 "wrong pose: sensor is in -Y up, wanted \+Y up" -- \
  "$IMUCAL" session --method gram-schmidt --input gs.csv
grep -q "done: gram-schmidt calibration from 3 poses" out.txt && ok "gram-schmidt completes" \
  || bad "gram-schmidt completes"
sim gs_yx.csv 1 +y:7 +x:7 +z:7
expect "--in-order rejects +y before +x" 1 "wrong pose: sensor is in \+Y up, wanted \+X up" -- \
  "$IMUCAL" session --method gram-schmidt --in-order --input gs_yx.csv

# incomplete: the gram-schmidt recording lacks -x and -z, and holds -y too briefly, for six-position
expect "incomplete session exits 1 naming the missing poses" 1 \
  "session incomplete: 3 of 6 poses captured .*missing: -X up, -Y up, -Z up" -- \
  "$IMUCAL" session --method six-position --input gs.csv
expect "a longer --still-s than the poses are held captures nothing" 1 "0 of 3 poses captured" -- \
  "$IMUCAL" session --method gram-schmidt --input gs.csv --still-s 30

# multi-position: 12 spread directions, one of them repeated 10 deg off
sim multi.csv 1 0.3,0.2,0.93:6 0.9,-0.3,0.3:6 -0.4,0.85,0.3:6 \
  -0.8,-0.5,0.3:6 0.2,-0.9,-0.3:6 0.9,0.3,-0.3:6 -0.2,0.4,-0.9:6 \
  -0.85,0.2,-0.45:6 0.5,0.7,-0.5:6 0.3,-0.4,0.85:6 0.45,-0.3,-0.85:6 \
  0.9,-0.14,0.46:5 -0.6,-0.6,-0.5:6
expect "multi-position completes with 12 poses" 0 "done: multi-position calibration from 12 poses" -- \
  "$IMUCAL" session --method multi-position --input multi.csv --poses 12 --no-progress
grep -Eq "rejected +pose already captured: [0-9.]+ deg from captured pose 2 \(need >= 30 deg\)" out.txt \
  && ok "repeated direction rejected" || bad "repeated direction rejected"
expect "multi-position incomplete with --poses 13" 1 "12 of 13 poses captured.*1 more direction" -- \
  "$IMUCAL" session --method multi-position --input multi.csv --poses 13

expect "unknown method is refused" 2 "method" -- \
  "$IMUCAL" session --method kalman --input six.csv

# --- issue 14 (methods): a pose 31 deg (28 deg seen through the sensor's errors) from every axis pose, next to a captured one, is
# "not at an axis pose", never a repeat; a gyroscope in raw counts (131 per deg/s, zero at
# 32768) never looks still with the thresholds in deg/s: said, with the option to give.
sim tilt31.csv 1 +x:7 "$(tilt +x 31)":6 +y:7
expect "a pose 31 deg from +X up after +x is not at an axis pose" 1 \
  "not at an axis pose: (2[6-9]|3[0-4])\.[0-9] deg from \+X up \(tolerance 10\.0 deg\)" -- \
  "$IMUCAL" session --method six-position --input tilt31.csv --no-progress
grep -q "already captured" out.txt && bad "the tilted pose is no repeat" || ok "the tilted pose is no repeat"
# the gyroscope in raw unsigned counts (the simulator's signed counts + 32768)
awk -F, -v OFS=, -v CONVFMT=%.17g 'NR > 1 { for (i = 2; i <= 4; ++i) $i /= 16384
  for (i = 5; i <= 7; ++i) $i += 32768 } 1' gs_counts.csv > gs_rawgyro.csv
expect "raw gyro counts: the session says the gyroscope never looked still and names the option" 1 \
  "0 of 3 poses captured.*gyroscope never looked still.*--gyro-units-per-dps 131" -- \
  "$IMUCAL" session --method gram-schmidt --input gs_rawgyro.csv
expect "raw gyro counts with --gyro-units-per-dps 131 complete" 0 \
  "done: gram-schmidt calibration from 3 poses" -- \
  "$IMUCAL" session --method gram-schmidt --input gs_rawgyro.csv --gyro-units-per-dps 131
# --- end of issue 14 (methods)

cli_test_finish
