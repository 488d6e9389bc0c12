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
