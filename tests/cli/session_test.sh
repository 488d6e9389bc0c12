#!/usr/bin/env bash
# End-to-end checks of `imucal session`: recordings written by a small python3
# generator (a sensor with known scale, misalignment and bias, noise, smooth
# moves between the poses, a repeated pose, a wrong pose, a jolt), replayed
# through the guided session.
# Usage: session_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

# --- the generator: gen.py OUT.csv LSB_PER_G POSE... ; a pose is "+x:7" (axis up, seconds
# still), "tilt+y:20:5" (+Y up tilted 20 deg towards +z, 5 s), "dir:X,Y,Z:7" (any
# direction) or "jolt+y:11:3" (+Y up 11 s, knocked 3 s in). Moves take 2 s.
cat > gen.py <<'PY'
import math, random, sys
out, lsb, specs = sys.argv[1], float(sys.argv[2]), sys.argv[3:]
rate = 100.0
A = [[1.021, 0.012, -0.015], [-0.009, 0.985, 0.018], [0.016, -0.011, 1.012]]
b = [0.031, -0.024, 0.017]
rng = random.Random(7)
sig_a, sig_g = 0.004, 0.05
def unit(v):
    n = math.sqrt(sum(x * x for x in v)); return [x / n for x in v]
def axis_vec(s):
    v = [0.0, 0.0, 0.0]; v["xyz".index(s[1])] = 1.0 if s[0] == "+" else -1.0; return v
poses = []
for s in specs:
    f = s.split(":")
    if f[0] == "dir":
        poses.append((unit([float(x) for x in f[1].split(",")]), float(f[2]), None))
    elif f[0].startswith("tilt"):
        u = axis_vec(f[0][4:]); i = [k for k in range(3) if u[k] != 0][0]
        side = [0.0, 0.0, 0.0]; side[(i + 1) % 3] = 1.0; a = math.radians(float(f[1]))
        poses.append((unit([math.cos(a) * u[k] + math.sin(a) * side[k] for k in range(3)]), float(f[2]), None))
    elif f[0].startswith("jolt"):
        poses.append((axis_vec(f[0][4:]), float(f[1]), float(f[2])))
    else:
        poses.append((axis_vec(f[0]), float(f[1]), None))
rows = []
def emit(u, w_dps, knock=0.0):
    t = len(rows) / rate
    a = [lsb * (sum(A[i][j] * u[j] for j in range(3)) + b[i] + knock * (1, -0.7, 0.5)[i]
                + rng.gauss(0, sig_a)) for i in range(3)]
    g = [w_dps[i] + (40, -25, 30)[i] * (knock != 0) + rng.gauss(0, sig_g) for i in range(3)]
    rows.append("%.4f,%.7g,%.7g,%.7g,%.5f,%.5f,%.5f" % ((t,) + tuple(a) + tuple(g)))
for k, (u, still, jolt) in enumerate(poses):
    n = int(round(still * rate))
    for i in range(n):
        emit(u, [0.0, 0.0, 0.0], 0.3 if jolt is not None and 0 <= i - int(jolt * rate) < 3 else 0.0)
    if k + 1 == len(poses):
        break
    v = poses[k + 1][0]
    c = max(-1.0, min(1.0, sum(u[i] * v[i] for i in range(3))))
    ang = math.acos(c)
    ax = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    axn = math.sqrt(sum(x * x for x in ax))
    ax = [x / axn for x in ax] if axn > 1e-12 else [1.0, 0.0, 0.0]
    m = int(round(2.0 * rate))
    for j in range(m):
        tau = (j + 1) / (m + 1)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / 2.0  # per second
        th = ang * s
        # Rodrigues: u rotated by th about ax (the up direction in the sensor frame).
        cr = [ax[1] * u[2] - ax[2] * u[1], ax[2] * u[0] - ax[0] * u[2], ax[0] * u[1] - ax[1] * u[0]]
        d = sum(ax[i] * u[i] for i in range(3))
        w = [u[i] * math.cos(th) + cr[i] * math.sin(th) + ax[i] * d * (1 - math.cos(th)) for i in range(3)]
        # the sensor turns the other way round the same axis
        emit(w, [-math.degrees(ang * ds) * ax[i] for i in range(3)])
with open(out, "w") as fh:
    fh.write("t,ax,ay,az,gx,gy,gz\n" + "\n".join(rows) + "\n")
PY

# six-position in any order: +z, -x, +z again, +y 20 deg off, +y jolted, -y, +x, -z
python3 gen.py six.csv 1 +z:7 -x:7 +z:5 tilt+y:20:5 jolt+y:11:3 -y:7 +x:7 -z:7 \
  && ok "generator writes the six-position recording" || bad "generator writes the six-position recording"

expect "six-position session completes and saves" 0 "(saved accelerometer calibration to|updated accelerometer block of) cal.json" -- \
  "$IMUCAL" session --method six-position --input six.csv --output cal.json
[ "$(grep -c 'captured  captured' out.txt)" -eq 6 ] && ok "six poses captured" || bad "six poses captured"
grep -Eq "rejected +pose already captured: \+Z up; wanted \+X up" out.txt \
  && ok "repeated pose rejected as already captured" || bad "repeated pose rejected as already captured"
grep -Eq "rejected +too far from the required direction \(2[0-9]\.[0-9] deg\): \+Y up" out.txt \
  && ok "tilted pose rejected as too far" || bad "tilted pose rejected as too far"
grep -Eq "rejected +moved during capture of \+Y up" out.txt \
  && ok "jolt rejected as moved during capture" || bad "jolt rejected as moved during capture"
[ "$(grep -c 'rejected ' out.txt)" -eq 3 ] && ok "exactly three rejections" || bad "exactly three rejections"
grep -Eq "^ +[0-9]+\.[0-9]+ s  done +done: six-position" out.txt && ok "done event with time" \
  || bad "done event with time"
grep -q "calibration (six-position)" out.txt && grep -q "poses:" out.txt \
  && ok "prints the final calibration" || bad "prints the final calibration"
python3 - cal.json <<'PY' && ok "saved matrix and bias match the generator's sensor" \
  || bad "saved matrix and bias match the generator's sensor"
import json, sys
c = json.load(open(sys.argv[1]))["accelerometer"]
S, bias = c["matrix"], c["bias"]
A = [[1.021, 0.012, -0.015], [-0.009, 0.985, 0.018], [0.016, -0.011, 1.012]]
b = [0.031, -0.024, 0.017]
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
python3 gen.py six_counts.csv 16384 +z:7 -x:7 +y:7 -y:7 +x:7 -z:7
expect "six-position in counts with --input-gravity" 0 "done: six-position" -- \
  "$IMUCAL" session --method six-position --input six_counts.csv --input-gravity 16384 --output cal.csv
[ "$(grep -c , cal.csv)" -eq 4 ] && ok "reference CSV written" || bad "reference CSV written"

# gram-schmidt: +x, -y (wrong pose), +y, +z
python3 gen.py gs.csv 1 +x:7 -y:5 +y:7 +z:7
expect "gram-schmidt names the wrong pose" 0 "wrong pose: sensor is in -Y up, wanted \+Y up" -- \
  "$IMUCAL" session --method gram-schmidt --input gs.csv
grep -q "done: gram-schmidt calibration from 3 poses" out.txt && ok "gram-schmidt completes" \
  || bad "gram-schmidt completes"
python3 gen.py gs_yx.csv 1 +y:7 +x:7 +z:7
expect "--in-order rejects +y before +x" 1 "wrong pose: sensor is in \+Y up, wanted \+X up" -- \
  "$IMUCAL" session --method gram-schmidt --in-order --input gs_yx.csv

# incomplete: the gram-schmidt recording lacks -x and -z, and holds -y too briefly, for six-position
expect "incomplete session exits 1 naming the missing poses" 1 \
  "session incomplete: 3 of 6 poses captured .*missing: -X up, -Y up, -Z up" -- \
  "$IMUCAL" session --method six-position --input gs.csv
expect "a longer --still-s than the poses are held captures nothing" 1 "0 of 3 poses captured" -- \
  "$IMUCAL" session --method gram-schmidt --input gs.csv --still-s 30

# multi-position: 12 spread directions, one of them repeated 10 deg off
python3 gen.py multi.csv 1 dir:0.3,0.2,0.93:6 dir:0.9,-0.3,0.3:6 dir:-0.4,0.85,0.3:6 \
  dir:-0.8,-0.5,0.3:6 dir:0.2,-0.9,-0.3:6 dir:0.9,0.3,-0.3:6 dir:-0.2,0.4,-0.9:6 \
  dir:-0.85,0.2,-0.45:6 dir:0.5,0.7,-0.5:6 dir:0.3,-0.4,0.85:6 dir:0.45,-0.3,-0.85:6 \
  dir:0.9,-0.14,0.46:5 dir:-0.6,-0.6,-0.5:6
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
python3 gen.py tilt31.csv 1 +x:7 tilt+x:31:6 +y:7
expect "a pose 31 deg from +X up after +x is not at an axis pose" 1 \
  "not at an axis pose: (2[6-9]|3[0-4])\.[0-9] deg from \+X up \(tolerance 10\.0 deg\)" -- \
  "$IMUCAL" session --method six-position --input tilt31.csv --no-progress
grep -q "already captured" out.txt && bad "the tilted pose is no repeat" || ok "the tilted pose is no repeat"
python3 - gs.csv gs_rawgyro.csv <<'PY'
import sys
src, dst = sys.argv[1], sys.argv[2]
with open(src) as f, open(dst, "w") as o:
    o.write(f.readline())
    for line in f:
        v = line.strip().split(",")
        o.write(",".join(v[:4] + ["%d" % round(32768 + 131 * float(x)) for x in v[4:7]]) + "\n")
PY
expect "raw gyro counts: the session says the gyroscope never looked still and names the option" 1 \
  "0 of 3 poses captured.*gyroscope never looked still.*--gyro-units-per-dps 131" -- \
  "$IMUCAL" session --method gram-schmidt --input gs_rawgyro.csv
expect "raw gyro counts with --gyro-units-per-dps 131 complete" 0 \
  "done: gram-schmidt calibration from 3 poses" -- \
  "$IMUCAL" session --method gram-schmidt --input gs_rawgyro.csv --gyro-units-per-dps 131
# --- end of issue 14 (methods)

cli_test_finish
