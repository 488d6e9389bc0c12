#!/usr/bin/env bash
# Table-driven bad-input test of the imucal tool: every row runs one command
# line on a prepared input and asserts its exit code (1 error, 2 usage, 3 check
# failed) and key words of its message (an extended regex). The inputs are
# made here from the tool's own demo and small literal files.
# Usage: bad_input_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
cli_test_setup "$WORK"

"$IMUCAL" demo --recording demo.csv --output cal.json > /dev/null 2>&1 || { echo "demo failed"; exit 1; }
cp demo.csv demo.orig && cp cal.json cal.orig
printf 't,ax,ay,az\n0,0,0,1\n0.01,0,abc,1\n' > badnum.csv
printf 't,ax,ay,az\n0,1e308,1e308,1e308\n0.01,-1e308,-1e308,-1e308\n0.02,1e308,1e308,1e308\n' > huge.csv
{ printf 't,ax,ay,az\n0,0,0,1\n'; head -c 2000000 /dev/zero | tr '\0' 1; printf '\n'; } > longline.csv
printf 't,ax,ay,az\n0,0,0,1\n0.01,\001\002\033zz,0,1\n' > binary.csv
{ printf 't,ax,ay,az\n0,0,0,1\n0.01,'; head -c 1000000 /dev/zero | tr '\0' a; printf ',0,1\n'; } > longfield.csv
printf '%s\n' '{"format": "imucal-calibration", "version": 1, "accelerometer": {"matrix": [[1,0,0],[0,1,0],[0,0,1]], "bias": [0,0,0], "bias": [1,1,1]}}' > dupkey.json
{ head -c 100000 /dev/zero | tr '\0' '['; head -c 100000 /dev/zero | tr '\0' ']'; } > deep.json
printf 't,gx,gy,gz\n0,0,0,1\n0.01,0,0,1\n' > gyro_only.csv
cp cal.json cal_as.txt
awk 'BEGIN { print "t,ax,ay,az"; for (i = 0; i < 300; ++i) printf "%d,0,0,1\n", i * 10 }' > ms_as_t.csv

# exit ~ regex ~ arguments (shell words)
while IFS='~' read -r code regex args; do
  code="${code// /}"
  [ -z "$code" ] && continue
  case "$code" in \#*) continue ;; esac
  regex="$(echo "$regex" | sed 's/^ *//; s/ *$//')"
  eval "set -- $args"
  expect "imucal $args" "$code" "$regex" -- "$IMUCAL" "$@"
done <<'TABLE'
# --- usage errors exit 2 (item 18: options that do nothing are refused)
2 ~ --pose goes with --procedure sequence ~ simulate --procedure six-position --pose +z:3 -o sim.csv
2 ~ --procedure sequence needs its poses ~ simulate --procedure sequence -o sim.csv
2 ~ --sensor ideal writes g and deg/s, not counts ~ simulate --sensor ideal --counts unsigned -o sim.csv
2 ~ --bias does nothing with --method six-position \(only gram-schmidt uses it\) ~ calibrate --method six-position --input demo.csv --input-gravity 16384 --bias 1,2,3
2 ~ --segments does nothing with --method multi-position ~ calibrate --method multi-position --input demo.csv --segments 5:1
2 ~ --channel goes with --method ellipsoid; without --method, imucal calibrate uses gram-schmidt: give --method ellipsoid ~ calibrate --input demo.csv --input-gravity 16384 --channel mag
2 ~ --target does nothing with --method six-position ~ calibrate --method six-position --input demo.csv --target 1
2 ~ --reject-sigma goes with --method ellipsoid; without --method ~ calibrate --input demo.csv --reject-sigma 3
2 ~ --input-gravity does nothing with --method ellipsoid ~ calibrate --method ellipsoid --input demo.csv --input-gravity 16384
2 ~ --gravity does nothing with --channel mag ~ calibrate --method ellipsoid --channel mag --input demo.csv --gravity 2
2 ~ --poses does nothing with --method gram-schmidt ~ session --method gram-schmidt --input demo.csv --poses 12
2 ~ --tolerance-deg does nothing with --method multi-position ~ session --method multi-position --input demo.csv --tolerance-deg 5
2 ~ --window-s requires --still ~ stats --input demo.csv --window-s 0.2
2 ~ (--still excludes --segments|--segments excludes --still) ~ stats --input demo.csv --still --segments 0:10
# --- item 19: NaN, negative and out-of-range numbers, ranges in words
2 ~ 'nan' is not a finite number > 0 ~ calibrate --input demo.csv --gravity nan
2 ~ 'nan' is not a finite number > 0 ~ stats --input demo.csv --rate nan
2 ~ 'inf' is not a finite number ~ apply --input demo.csv --calibration cal.json --output o.csv --replacement inf
2 ~ '-1' is not a whole number ~ stats --input demo.csv --skip-lines -1
1 ~ demo.csv:11:1: ~ stats --input demo.csv --skip-lines 010
2 ~ 'nan' is not a finite number > 0 ~ check-pose --input demo.csv --target +z --tolerance-deg nan
2 ~ '-1' is not a finite number > 0 ~ calibrate --input demo.csv --gravity -1
2 ~ 'x' is not a finite number >= 0 ~ calibrate --input demo.csv --input-gravity x
2 ~ --frobnicate ~ stats --input demo.csv --frobnicate
2 ~ kalman ~ calibrate --input demo.csv --method kalman
2 ~ --output - and --json ~ calibrate --input demo.csv --input-gravity 16384 --output - --json
# --- errors exit 1, named with file:line:column
1 ~ badnum.csv:3:[0-9]+: ~ stats --input badnum.csv
1 ~ --output 'cal.json' is the same file as --calibration 'cal.json' ~ apply --input demo.csv --calibration cal.json --output cal.json
1 ~ --output 'demo.csv' is the same file as --input 'demo.csv' ~ calibrate --input demo.csv --input-gravity 16384 --output demo.csv
1 ~ unknown extension.*\.json.*\.csv ~ calibrate --input demo.csv --input-gravity 16384 --output cal.txt
1 ~ is a directory ~ apply --input demo.csv --calibration cal.json --output .
# --- readers: bounded lines, overflow, escaped and cut values, files of other shapes
1 ~ longline.csv:3:1: line 3 is longer than 1048576 bytes ~ stats --input longline.csv
1 ~ longer than 1048576 bytes ~ stats --input /dev/zero
1 ~ longer than 1048576 bytes ~ apply --input /dev/zero --calibration cal.json --output o.csv
1 ~ sample [0-9]+.*overflow ~ stats --input huge.csv
1 ~ \\x01\\x02\\x1b ~ stats --input binary.csv
1 ~ longfield.csv:3:[0-9]+:.*aaaa… ~ stats --input longfield.csv
1 ~ calibrates no channel that 'gyro_only.csv' has ~ apply --input gyro_only.csv --calibration cal.json --output o.csv
1 ~ has no accelerometer columns \(ax, ay, az\); this command needs them ~ calibrate --input gyro_only.csv --input-gravity 16384
0 ~ --time-scale ~ stats --input ms_as_t.csv
0 ~ sample rate: 100\.000 Hz ~ stats --input ms_as_t.csv --time-scale ms
2 ~ --time-scale ~ stats --input demo.csv --time-scale hours
# --- calibration and placement files: duplicate keys, nesting, size, sniffing
1 ~ dupkey.json:[0-9]+:[0-9]+:.*duplicate key "bias" ~ apply --input demo.csv --calibration dupkey.json --output o.csv
1 ~ deep.json:1:65: nesting deeper than 64 ~ apply --input demo.csv --calibration deep.json --output o.csv
1 ~ nesting deeper than 64 ~ placement --model deep.json --input pelvis=demo.csv
1 ~ larger than 64 MiB ~ apply --input demo.csv --calibration /dev/zero --output o.csv
0 ~ applied accelerometer calibration ~ apply --input demo.csv --calibration cal_as.txt --output o2.csv
# --- imucal simulate: a bad --pose or --noise names the value and the expected form
1 ~ --pose: '\+q:3': '\+q' is not an axis or a nonzero direction \(expected UP:STILL_S ~ simulate --procedure sequence --pose +q:3 -o sim.csv
1 ~ --pose: '\+z:3:-1': '-1' is not a number of seconds from 0 to 86400 ~ simulate --procedure sequence --pose +z:3:-1 -o sim.csv
1 ~ --noise: 'qx:1:1': unknown channel 'qx' \(expected CHANNEL:N:K ~ simulate --procedure still --duration-s 2 --noise qx:1:1 -o sim.csv
TABLE

# A block device (a disk) is never written.
blk=""
for d in /dev/vda /dev/sda /dev/nvme0n1 /dev/loop0; do [ -b "$d" ] && { blk="$d"; break; }; done
if [ -n "$blk" ]; then
  expect "a block device as --output is refused" 1 "is a block device" -- \
    "$IMUCAL" apply --input demo.csv --calibration cal.json --output "$blk"
else
  echo "skip a block device as --output: no block device on this machine"
fi

# A 1 MB field is cut in the message, not echoed whole.
"$IMUCAL" stats --input longfield.csv > out.txt 2>&1
[ "$(wc -c < out.txt)" -lt 2000 ] && ok "a 1 MB field is cut in the message ($(wc -c < out.txt) bytes)" \
  || bad "a 1 MB field is cut in the message ($(wc -c < out.txt) bytes)"
# Binary bytes are escaped, never sent raw to the terminal.
"$IMUCAL" stats --input binary.csv > out.txt 2>&1
! LC_ALL=C grep -q $'[\x01\x02\x1b]' out.txt && ok "binary bytes are escaped in the message" \
  || bad "binary bytes are escaped in the message"

# Ranges are said in words, never as a 309-digit number.
for opt in "calibrate --input demo.csv --gravity -1" "calibrate --input demo.csv --input-gravity -5" \
           "session --method six-position --input demo.csv --still-s -1" \
           "monitor --input demo.csv --target +z --speed -2" "stats --input demo.csv --rate 0"; do
  "$IMUCAL" $opt > out.txt 2>&1
  rc=$?
  [ "$rc" -eq 2 ] && ! grep -Eq '[0-9]{20}' out.txt && ok "range in words, exit 2: $opt" \
    || bad "range in words, exit 2: $opt (exit $rc)"
done

cmp -s demo.csv demo.orig && cmp -s cal.json cal.orig \
  && ok "the inputs are unchanged by every row above" || bad "the inputs are unchanged by every row above"

cli_test_finish
