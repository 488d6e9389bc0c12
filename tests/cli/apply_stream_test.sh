#!/usr/bin/env bash
# `imucal apply` streaming: file and pipe input/output, values against an
# independent computation, NaN handling, errors, atomic output, and flat peak
# memory on a generated stream of IMUCAL_APPLY_STREAM_ROWS rows (default 10^7).
# Usage: apply_stream_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
BIG_ROWS="${IMUCAL_APPLY_STREAM_ROWS:-10000000}"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

"$IMUCAL" demo --recording demo.csv --output cal.json > /dev/null 2>&1 || { echo "demo failed"; exit 1; }

# --- file to file, with the summary line
expect "apply file -> file prints the summary" 0 \
  "summary: [0-9]+ samples, 1 sensor, 0 non-finite" -- \
  "$IMUCAL" apply --input demo.csv --calibration cal.json --output calibrated.csv
grep -q "applied accelerometer calibration" out.txt && ok "apply names the calibrated channel" \
  || bad "apply names the calibrated channel"
ls calibrated.csv.tmp.* > /dev/null 2>&1 && bad "no temporary file is left" || ok "no temporary file is left"

# --- values: S (raw - b) computed independently from cal.json
python3 - demo.csv calibrated.csv cal.json <<'PY' && ok "calibrated values match S (raw - b)" || bad "calibrated values match S (raw - b)"
import csv, json, sys
raw = list(csv.DictReader(open(sys.argv[1])))
out = list(csv.DictReader(open(sys.argv[2])))
c = json.load(open(sys.argv[3]))["accelerometer"]
S, b = c["matrix"], c["bias"]
assert len(raw) == len(out) and len(raw) > 1000, (len(raw), len(out))
assert list(out[0].keys()) == list(raw[0].keys()), (out[0].keys(), raw[0].keys())
worst = 0.0
for r, o in zip(raw, out):
    x = [float(r[k]) - b[i] for i, k in enumerate(("ax", "ay", "az"))]
    for i, k in enumerate(("ax", "ay", "az")):
        e = sum(S[i][j] * x[j] for j in range(3))
        m = sum(abs(S[i][j] * x[j]) for j in range(3)) + sum(abs(S[i][j] * b[j]) for j in range(3))
        worst = max(worst, abs(float(o[k]) - e) / (m * 2.0 ** -52))
    assert r["t"] == o["t"] and r["gx"] == o["gx"] and r["temp"] == o["temp"]
sys.exit(0 if worst < 16 else 1)
PY

# --- pipe: stdin -> stdout gives the same bytes; the summary goes to stderr
cat demo.csv | "$IMUCAL" apply --input - --calibration cal.json --output - > piped.csv 2> piped.err
cmp -s piped.csv calibrated.csv && ok "stdin -> stdout gives the same bytes as file -> file" \
  || bad "stdin -> stdout gives the same bytes as file -> file"
grep -q "summary:" piped.err && ok "summary on stderr when writing to stdout" \
  || bad "summary on stderr when writing to stdout"
expect "json summary" 0 '"samples_per_s"' -- \
  "$IMUCAL" apply --input demo.csv --calibration cal.json --output c2.json.csv --json
expect "small chunks give the same output" 0 "summary" -- \
  "$IMUCAL" apply --input demo.csv --calibration cal.json --output chunked.csv --chunk-rows 7
cmp -s chunked.csv calibrated.csv && ok "chunk size does not change the output" \
  || bad "chunk size does not change the output"

# --- non-finite input: counted, propagated or replaced
printf 't,ax,ay,az\n0,0.1,0.2,1\n0.01,nan,0.2,1\n0.02,0.1,inf,1\n0.03,0.1,0.2,1\n' > nan.csv
printf '0.5,0,0\n0,2,0\n0,0,1\n0.1,0,0\n' > small_cal.csv
expect "NaN and Inf are counted" 0 "4 samples, 1 sensor, 2 non-finite \(propagate\)" -- \
  "$IMUCAL" apply --input nan.csv --calibration small_cal.csv --output nan_out.csv
sed -n 3p nan_out.csv | grep -q "nan" && ok "propagate keeps NaN" || bad "propagate keeps NaN"
expect "replace policy" 0 "2 non-finite \(replace\)" -- \
  "$IMUCAL" apply --input nan.csv --calibration small_cal.csv --output rep.csv --non-finite replace --replacement -1
[ "$(sed -n 3p rep.csv)" = "0.01,-1,-1,-1" ] && [ "$(sed -n 2p rep.csv)" = "0,0,0.4,1" ] \
  && ok "replace writes the replacement, others calibrated" || bad "replace writes the replacement, others calibrated"

# --- errors: named with file:line, nothing written
printf 't,ax,ay,az\n0,0,0,1\n0.01,0,0\n' > ragged.csv
expect "ragged row is named" 1 "ragged.csv:3:" -- \
  "$IMUCAL" apply --input ragged.csv --calibration cal.json --output r.csv
[ ! -e r.csv ] && ! ls r.csv.tmp.* > /dev/null 2>&1 && ok "nothing written after an error" \
  || bad "nothing written after an error"
printf 't,ax,ay,az\n0,0,0,1\n0,0,0,1\n' > dup.csv
expect "repeated timestamp is named" 1 "dup.csv:3:1: timestamp" -- \
  "$IMUCAL" apply --input dup.csv --calibration cal.json --output d.csv
expect "missing input is named" 1 "nope.csv" -- \
  "$IMUCAL" apply --input nope.csv --calibration cal.json --output d.csv
printf 't,gx,gy,gz\n0,0,0,1\n' > gyro_only.csv
expect "a file without the calibrated channel is refused" 1 "calibrates no channel that 'gyro_only.csv' has" -- \
  "$IMUCAL" apply --input gyro_only.csv --calibration cal.json --output d.csv

# --- column names: calibrated channels named with their block's output unit,
# every other column copied as text under its input name, in input order.
# Raw unsigned counts (zero at 32768) from the simulator, its true calibration
# (counts -> g, counts -> rad/s with a g-sensitivity), and extra columns: a
# sequence number first, a host clock and a label after the sensor columns.
"$IMUCAL" simulate --procedure six-position --counts unsigned -o six.csv --truth truth.json > /dev/null 2>&1 \
  || { echo "simulate failed"; exit 1; }
python3 - <<'PY'
import csv
rows = list(csv.reader(open('six.csv')))
assert rows[0] == ['t', 'ax', 'ay', 'az', 'gx', 'gy', 'gz'], rows[0]
with open('extra.csv', 'w') as f:
    f.write('seq,time,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,host_ms,note\n')
    for i, r in enumerate(rows[1:]):
        f.write('%07d,%s,%s,%s,%s,%s,%s,%s,%d.50,"pose %d"\n' % (i, *r, 1000 + 10 * i, i // 1000))
PY
expect "apply to raw counts with extra columns" 0 "applied accelerometer gyroscope calibration" -- \
  "$IMUCAL" apply --input extra.csv --calibration truth.json --output extra_cal.csv --no-progress
[ "$(head -1 extra_cal.csv)" = "seq,time,ax_g,ay_g,az_g,gx_rads,gy_rads,gz_rads,host_ms,note" ] \
  && ok "header: calibrated columns with their units, the others under their names, in input order" \
  || bad "header: calibrated columns with their units, the others under their names, in input order ($(head -1 extra_cal.csv))"
python3 - extra.csv extra_cal.csv truth.json <<'PY' && ok "extra columns copied byte for byte, counts calibrated (with g-sensitivity)" \
  || bad "extra columns copied byte for byte, counts calibrated (with g-sensitivity)"
import csv, json, sys
raw = list(csv.reader(open(sys.argv[1])))[1:]
out = list(csv.reader(open(sys.argv[2])))[1:]
lines = open(sys.argv[2]).read().splitlines()[1:]
cal = json.load(open(sys.argv[3]))
A, G = cal["accelerometer"], cal["gyroscope"]
def apply(S, x):
    return [sum(S[i][j] * x[j] for j in range(3)) for i in range(3)]
assert len(raw) == len(out) > 1000
worst = 0.0
for r, o, line in zip(raw, out, lines):
    # passed through: seq with its leading zeros, the time, the host clock as written
    assert line.split(",")[0] == r[0] and o[1] == r[1] and line.split(",")[8] == r[8], (r, line)
    assert o[9] == r[9], (o[9], r[9])
    a = apply(A["matrix"], [float(r[2 + i]) - A["bias"][i] for i in range(3)])
    ka = apply(G["g_sensitivity"], a)
    g = apply(G["matrix"], [float(r[5 + i]) - G["bias"][i] - ka[i] for i in range(3)])
    for want, got in zip(a + g, o[2:8]):
        worst = max(worst, abs(float(got) - want) / (1e-3 + abs(want)))
sys.exit(0 if worst < 1e-9 else 1)
PY
# read back by imucal itself: the names say g and rad/s
expect "the output reads back (stats names the units from the columns)" 0 \
  "column names say accelerometer in g, gyroscope in rad/s" -- \
  "$IMUCAL" stats --input extra_cal.csv
"$IMUCAL" stats --input extra_cal.csv --segments 100:400 --json > stats.json 2> /dev/null
python3 - stats.json <<'PY' && ok "calibrated counts read back as 1 g" || bad "calibrated counts read back as 1 g"
import json, sys, math
m = json.load(open(sys.argv[1]))["blocks"][0]["accel"]["mean"]
sys.exit(0 if abs(math.sqrt(sum(v * v for v in m)) - 1.0) < 5e-3 else 1)
PY
expect "calibrate on the output says it is calibrated already" 0 "input already calibrated" -- \
  "$IMUCAL" calibrate --method six-position --input extra_cal.csv

# a channel without block passes through under its name; other units; --rate
python3 - <<'PY'
import json
t = json.load(open('truth.json'))
acc = dict(t['accelerometer'], units={'input': 'counts', 'output': 'm/s^2'})
json.dump({'format': 'imucal-calibration', 'version': 1, 'accelerometer': acc}, open('acc_only.json', 'w'))
gyr = dict(t['gyroscope'], units={'input': 'counts', 'output': 'deg/s'})
del gyr['g_sensitivity']
mag = {'matrix': [[0.15, 0, 0], [0, 0.15, 0], [0, 0, 0.15]], 'bias': [1, 2, 3], 'units': {'output': 'mG'}}
json.dump({'format': 'imucal-calibration', 'version': 1, 'gyroscope': gyr, 'magnetometer': mag}, open('gm.json', 'w'))
rows = open('six.csv').read().splitlines()
with open('mag.csv', 'w') as f:
    f.write('ax,ay,az,gyro_x,gyro_y,gyro_z,mag_x,mag_y,mag_z,temp_c\n')
    for i, r in enumerate(rows[1:]):
        f.write('%s,%d,%d,%d,25.5\n' % (','.join(r.split(',')[1:]), 100 + i % 7, -200, 300))
PY
expect "accelerometer block only: the gyroscope passes through" 0 "applied accelerometer calibration" -- \
  "$IMUCAL" apply --input extra.csv --calibration acc_only.json --output acc_only.csv --no-progress
[ "$(head -1 acc_only.csv)" = "seq,time,ax_mps2,ay_mps2,az_mps2,gyr_x,gyr_y,gyr_z,host_ms,note" ] \
  && [ "$(sed -n 2p acc_only.csv | cut -d, -f6-8)" = "$(sed -n 2p extra.csv | cut -d, -f6-8)" ] \
  && ok "m/s^2 named ax_mps2; the raw gyroscope keeps its names and text" \
  || bad "m/s^2 named ax_mps2; the raw gyroscope keeps its names and text ($(head -1 acc_only.csv))"
expect "--rate: a first column t_s, deg/s and a unit in brackets" 0 "applied gyroscope magnetometer" -- \
  "$IMUCAL" apply --input mag.csv --rate 100 --calibration gm.json --output gm_out.csv --no-progress
[ "$(head -1 gm_out.csv)" = "t_s,ax,ay,az,gx_dps,gy_dps,gz_dps,mx [mG],my [mG],mz [mG],temp_c" ] \
  && [ "$(sed -n 3p gm_out.csv | cut -d, -f1)" = "0.01" ] && [ "$(sed -n 2p gm_out.csv | cut -d, -f11)" = "25.5" ] \
  && ok "header with t_s and mx [mG]; time from the rate; temperature copied" \
  || bad "header with t_s and mx [mG]; time from the rate; temperature copied ($(head -1 gm_out.csv))"
expect "that output reads back" 0 "column names say .*gyroscope in deg/s" -- \
  "$IMUCAL" stats --input gm_out.csv
# a text field holding a comma (a ';' file) is quoted, RFC 4180
printf 't;ax;ay;az;note\n0;0;0;1;a,b\n0.01;0;0;1;"say ""hi"""\n' > semi.csv
expect "semicolon file" 0 "applied" -- \
  "$IMUCAL" apply --input semi.csv --calibration small_cal.csv --output semi_out.csv --no-progress
[ "$(sed -n 2p semi_out.csv)" = '0,-0.05,0,1,"a,b"' ] && ok "a field with a comma is quoted" \
  || bad "a field with a comma is quoted ($(sed -n 2p semi_out.csv))"

# --- progress on a terminal: script(1) gives the command a pseudo-terminal;
# the input arrives in two bursts 0.6 s apart, so at least one update is due.
if command -v script > /dev/null 2>&1; then
  cat > burst.sh <<'EOF'
#!/usr/bin/env bash
# burst.sh IMUCAL [OPTION]: 2 x 20000 rows, 0.6 s apart, through imucal apply.
{
  echo t,ax,ay,az
  awk 'BEGIN { for (i = 0; i < 20000; i++) printf "%d,0.1,0.2,1\n", i }'
  sleep 0.6
  awk 'BEGIN { for (i = 20000; i < 40000; i++) printf "%d,0.1,0.2,1\n", i }'
} | "$1" apply --input - --calibration small_cal.csv --output tty_out.csv ${2:+"$2"}
EOF
  script -qec "bash burst.sh '$IMUCAL'" /dev/null > tty.txt 2>&1
  tr '\r' '\n' < tty.txt | grep -Eq "^[0-9]+ samples +[0-9.]+ MB +[0-9.]+ MB/s" \
    && ok "a terminal shows the progress (samples, MB, MB/s)" \
    || { bad "a terminal shows the progress (samples, MB, MB/s)"; cat -v tty.txt; }
  grep -q "summary: 40000 samples" tty.txt && [ "$(wc -l < tty_out.csv)" -eq 40001 ] \
    && ok "the summary follows the progress, all rows written" \
    || bad "the summary follows the progress, all rows written"
  script -qec "bash burst.sh '$IMUCAL' --no-progress" /dev/null > tty2.txt 2>&1
  grep -q "summary: 40000 samples" tty2.txt && ! tr '\r' '\n' < tty2.txt | grep -Eq "^[0-9]+ samples +[0-9.]+ MB" \
    && ok "--no-progress prints no progress on a terminal" \
    || bad "--no-progress prints no progress on a terminal"
else
  echo "script(1) not found: the terminal progress check is skipped"
fi

# --- constant memory: peak RSS at 10^5 rows and at BIG_ROWS rows
python3 - "$IMUCAL" "$BIG_ROWS" small_cal.csv <<'PY' > mem.txt 2>&1 && ok "peak memory stays flat ($(tail -1 mem.txt))" || { bad "peak memory stays flat"; cat mem.txt; }
import os, subprocess, sys, time
imucal, big, cal = sys.argv[1], int(sys.argv[2]), sys.argv[3]
def run(rows):
    gen = subprocess.Popen(["awk", "BEGIN{print \"t,ax,ay,az\"; for(i=0;i<%d;i++) printf \"%%d,%%.5f,%%.5f,1\\n\", i, (i%%977)/977.0, (i%%313)/313.0}" % rows],
                           stdout=subprocess.PIPE)
    t0 = time.time()
    app = subprocess.Popen([imucal, "apply", "--input", "-", "--calibration", cal, "--output", "-",
                            "--no-progress"], stdin=gen.stdout, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    gen.stdout.close()
    lines = 0
    for chunk in iter(lambda: app.stdout.read(1 << 20), b""):
        lines += chunk.count(b"\n")
    _, status, ru = os.wait4(app.pid, 0)
    gen.wait()
    err = app.stderr.read().decode()
    if status != 0 or lines != rows + 1 or ("%d samples" % rows) not in err:
        print("run of", rows, "rows failed:", status, lines, err)
        sys.exit(1)
    return ru.ru_maxrss / 1024.0, time.time() - t0  # MiB, s
small, ts = run(100000)
large, tl = run(big)
print("peak RSS %.1f MiB at 1e5 rows, %.1f MiB at %d rows (%.1f s)" % (small, large, big, tl))
sys.exit(0 if large <= small + 8.0 else 1)
PY

# --- a live pipe is calibrated as it arrives, not when it ends (or a megabyte later)
mkfifo live.fifo
(head -n 101 demo.csv; exec sleep 30) > live.fifo &
feeder=$!
"$IMUCAL" apply --input live.fifo --calibration cal.json --output - > live_out.csv 2> /dev/null &
pid=$!
for _ in $(seq 200); do [ "$(wc -l < live_out.csv)" -ge 101 ] && break; sleep 0.05; done
lines=$(wc -l < live_out.csv)
kill "$feeder" 2> /dev/null; wait "$feeder" 2> /dev/null; wait "$pid"
[ "$lines" -eq 101 ] && ok "a live pipe's 100 rows are out while the pipe is still open" \
  || bad "a live pipe's 100 rows are out while the pipe is still open (got $lines lines)"

cli_test_finish
