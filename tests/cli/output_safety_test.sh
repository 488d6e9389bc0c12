#!/usr/bin/env bash
# Nothing a user owns is destroyed by an imucal output: devices, FIFOs and
# links survive, an output that is an input is refused, one calibration block
# is updated and the others kept, signals leave the old output and no
# temporary file, a SIGKILLed run's temporary file is removed by the next run,
# and command-line mistakes exit 2.
# Usage: output_safety_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

"$IMUCAL" demo --recording demo.csv --output cal.json > /dev/null 2>&1 || { echo "demo failed"; exit 1; }
G=(--input-gravity 16384)

no_temps() { ! ls -a "$@" 2> /dev/null | grep -q '\.tmp\.'; }
is_chr() { [ -c "$1" ]; }

# --- 1. devices, FIFOs, links and directories
for cmd in "apply --input demo.csv --calibration cal.json --output /dev/null" \
           "calibrate --input demo.csv ${G[*]} --output /dev/null" \
           "demo --output /dev/null" \
           "demo --recording /dev/null --output d1.json"; do
  expect "--output /dev/null works: $cmd" 0 "" -- "$IMUCAL" $cmd
  is_chr /dev/null && ok "/dev/null is still a character device after: $cmd" \
    || bad "/dev/null is still a character device after: $cmd"
done
no_temps /dev && ok "no temporary file in /dev" || bad "no temporary file in /dev"

mkfifo out.fifo
cat out.fifo > from_fifo.txt &
reader=$!
expect "apply writes into a FIFO" 0 "applied accelerometer" -- \
  "$IMUCAL" apply --input demo.csv --calibration cal.json --output out.fifo
wait "$reader"
[ -p out.fifo ] && ok "the FIFO is still a FIFO" || bad "the FIFO is still a FIFO"
[ "$(head -c 10 from_fifo.txt)" = "t,ax,ay,az" ] && [ "$(wc -l < from_fifo.txt)" -eq "$(wc -l < demo.csv)" ] \
  && ok "the FIFO's reader got the whole calibrated recording" || bad "the FIFO's reader got the whole calibrated recording"

mkdir -p real
echo old > real/target.csv
ln -s real/target.csv link.csv
expect "apply through a symbolic link" 0 "applied" -- \
  "$IMUCAL" apply --input demo.csv --calibration cal.json --output link.csv
[ -L link.csv ] && [ "$(head -c 10 real/target.csv)" = "t,ax,ay,az" ] \
  && ok "the link stays a link and its target is written" || bad "the link stays a link and its target is written"
no_temps . real && ok "no temporary file beside the link or its target" || bad "no temporary file beside the link or its target"

mkdir adir
expect "a directory as --output is refused" 1 "is a directory" -- \
  "$IMUCAL" apply --input demo.csv --calibration cal.json --output adir
expect "a missing folder is named" 1 "folder 'nodir' does not exist" -- \
  "$IMUCAL" calibrate --input demo.csv "${G[@]}" --output nodir/cal.json

# --- '-' is standard output for every output
"$IMUCAL" calibrate --input demo.csv "${G[@]}" --output - > std.json 2> std.err
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); assert "accelerometer" in d' std.json \
  && ok "calibrate --output - writes the calibration alone to stdout" || bad "calibrate --output - writes the calibration alone to stdout"
grep -q "saved accelerometer calibration to standard output" std.err \
  && ok "calibrate --output - reports on stderr" || bad "calibrate --output - reports on stderr"
"$IMUCAL" demo --output - > demo_std.json 2> /dev/null
python3 -c 'import json,sys; json.load(open(sys.argv[1]))' demo_std.json \
  && ok "demo --output - writes JSON alone to stdout" || bad "demo --output - writes JSON alone to stdout"
"$IMUCAL" demo --recording - --output d2.json > demo_std.csv 2> /dev/null
[ "$(head -c 10 demo_std.csv)" = "t,ax,ay,az" ] && [ "$(wc -l < demo_std.csv)" -eq "$(wc -l < demo.csv)" ] \
  && ok "demo --recording - writes the recording alone to stdout" || bad "demo --recording - writes the recording alone to stdout"
expect "--output - with --json is a usage error" 2 "both write to standard output" -- \
  "$IMUCAL" calibrate --input demo.csv "${G[@]}" --output - --json

# --- 2. an output that is an input
cp demo.csv rec.csv
cp cal.json cal_keep.json
expect "calibrate -o onto its own input is refused" 1 "--output 'rec.csv' is the same file as --input 'rec.csv'" -- \
  "$IMUCAL" calibrate --input rec.csv "${G[@]}" --output rec.csv
cmp -s rec.csv demo.csv && ok "the recording is untouched" || bad "the recording is untouched"
expect "apply -o onto its calibration is refused" 1 "same file as --calibration 'cal.json'" -- \
  "$IMUCAL" apply --input demo.csv --calibration cal.json --output cal.json
cmp -s cal.json cal_keep.json && ok "the calibration is untouched" || bad "the calibration is untouched"
ln -s rec.csv alias.csv
expect "an input reached through a link is recognised" 1 "same file as --input" -- \
  "$IMUCAL" apply --input alias.csv --calibration cal.json --output rec.csv
cmp -s rec.csv demo.csv && ok "the recording is untouched (link)" || bad "the recording is untouched (link)"
expect "session -o onto its input is refused" 1 "same file as --input" -- \
  "$IMUCAL" session --method gram-schmidt --input rec.csv --input-gravity 16384 --output rec.csv
cmp -s rec.csv demo.csv && ok "the recording is untouched (session)" || bad "the recording is untouched (session)"
expect "demo --recording onto --output is refused" 2 "same file" -- \
  "$IMUCAL" demo --recording same.json --output same.json

# --- 3. one block updated, the others kept
# magnetometer points on an ellipsoid: 600 directions of a simulated hand-held session
# (`imucal simulate`), scaled and offset by awk
"$IMUCAL" simulate --procedure multi-position --sensor ideal --poses 41 -o mp_ideal.csv > /dev/null \
  || bad "simulate the magnetometer directions"
awk -F, 'NR == 1 { print "t,ax,ay,az,mx,my,mz"; next } NR % 80 == 0 && n < 600 {
  printf "%.3f,0,0,1,%.6f,%.6f,%.6f\n", n++ * 0.01, 40 * 1.05 * $2 + 12, 40 * 0.97 * $3 - 7, 40 * 1.01 * $4 + 30 }' \
  mp_ideal.csv > magrec.csv
cp cal_keep.json both.json
expect "a magnetometer block is added to an accelerometer file" 0 \
  "updated magnetometer block of both.json; kept accelerometer" -- \
  "$IMUCAL" calibrate --method ellipsoid --channel mag --input magrec.csv --output both.json
python3 - both.json cal_keep.json <<'PY' && ok "both blocks are in the file, the accelerometer unchanged" || bad "both blocks are in the file, the accelerometer unchanged"
import json, sys
d, old = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
sys.exit(0 if "magnetometer" in d and d["accelerometer"] == old["accelerometer"] else 1)
PY
expect "--replace rewrites the file" 0 "saved magnetometer calibration to both.json" -- \
  "$IMUCAL" calibrate --method ellipsoid --channel mag --input magrec.csv --output both.json --replace
python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if "accelerometer" not in d and "magnetometer" in d else 1)' both.json \
  && ok "--replace keeps only the new block" || bad "--replace keeps only the new block"
echo "my notes" > notes.json
expect "an existing file that is no calibration is refused" 1 "exists and is not a calibration file.*--replace" -- \
  "$IMUCAL" calibrate --input demo.csv "${G[@]}" --output notes.json
[ "$(cat notes.json)" = "my notes" ] && ok "the other file is untouched" || bad "the other file is untouched"
expect "a magnetometer block is not saved as the reference CSV" 1 "accelerometer calibration only" -- \
  "$IMUCAL" calibrate --method ellipsoid --channel mag --input magrec.csv --output mag.csv
[ ! -e mag.csv ] && ok "no CSV written for the magnetometer" || bad "no CSV written for the magnetometer"
expect "an unknown extension is refused on write" 1 "unknown extension" -- \
  "$IMUCAL" calibrate --input demo.csv "${G[@]}" --output cal.txt

# --- 5. signals during apply: old output intact, no temporary file left
# The feeder writes more than the reader's buffer, then holds the FIFO open:
# apply has calibrated and written part of it and waits for more. Job control
# (set -m) so that a background job does not start with SIGINT ignored.
awk 'BEGIN { print "t,ax,ay,az"
  for (i = 0; i < 200000; ++i) printf "%.2f,%d,%d,%d\n", i * 0.01, 573 + i % 7, -344, 16384 + 770 }' > long.csv
echo "previous output" > big.csv
mkfifo in.fifo
set -m
for sig in INT TERM HUP KILL; do
  (cat long.csv; exec sleep 60) > in.fifo &
  feeder=$!
  "$IMUCAL" apply --input in.fifo --calibration cal.json --output big.csv --no-progress > /dev/null 2>&1 &
  pid=$!
  for _ in $(seq 200); do ls -a | grep -q '^big\.csv\.tmp\.' && break; sleep 0.05; done
  sleep 0.3
  ls -a | grep -q '^big\.csv\.tmp\.' && ok "SIG$sig: apply has its temporary file open" \
    || bad "SIG$sig: apply has its temporary file open"
  kill -"$sig" "$pid"
  wait "$pid"
  rc=$?
  kill "$feeder" 2> /dev/null; wait "$feeder" 2> /dev/null
  [ "$rc" -gt 128 ] && ok "SIG$sig: apply ends by the signal (exit $rc)" || bad "SIG$sig: apply ends by the signal (exit $rc)"
  [ "$(cat big.csv)" = "previous output" ] && ok "SIG$sig: the old output is intact" || bad "SIG$sig: the old output is intact"
  if [ "$sig" = KILL ]; then
    ls -a | grep -q '^big\.csv\.tmp\.' && ok "SIGKILL leaves the temporary file (nothing can remove it)" \
      || bad "SIGKILL leaves the temporary file (nothing can remove it)"
    expect "the next run names and removes the stale temporary file" 0 \
      "removed stale temporary file 'big\.csv\.tmp\.$pid\." -- \
      "$IMUCAL" apply --input demo.csv --calibration cal.json --output big.csv
  fi
  no_temps . && ok "SIG$sig: no temporary file is left" || bad "SIG$sig: no temporary file is left"
done
[ "$(head -c 10 big.csv)" = "t,ax,ay,az" ] && ok "the run after SIGKILL wrote the output" || bad "the run after SIGKILL wrote the output"

# calibrate interrupted while reading its input: the old calibration stays
cp cal_keep.json k.json
(cat long.csv; exec sleep 60) > in.fifo &
feeder=$!
"$IMUCAL" calibrate --input in.fifo "${G[@]}" --output k.json > /dev/null 2>&1 &
pid=$!
sleep 0.5
kill -TERM "$pid"; wait "$pid"; rc=$?
kill "$feeder" 2> /dev/null; wait "$feeder" 2> /dev/null
[ "$rc" -gt 128 ] && cmp -s k.json cal_keep.json && no_temps . \
  && ok "calibrate interrupted: the old calibration intact, nothing left" \
  || bad "calibrate interrupted: the old calibration intact, nothing left (exit $rc)"
set +m

# --- exit codes of command-line mistakes: 2, not CLI11's 105-114
expect "unknown option exits 2" 2 "--frobnicate" -- "$IMUCAL" stats --input demo.csv --frobnicate
expect "missing required option exits 2" 2 "--input" -- "$IMUCAL" stats
expect "bad option value exits 2" 2 "method" -- "$IMUCAL" calibrate --input demo.csv --method kalman
expect "no command exits 2" 2 "" -- "$IMUCAL"
expect "--help exits 0" 0 "calibrate" -- "$IMUCAL" --help

cli_test_finish
