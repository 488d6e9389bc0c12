#!/usr/bin/env bash
# --json errors of imucal: with --json a failing command prints {"command", "version",
# "error": {"code", "message"}} on stdout (validated against cmake/schema/error.schema.json
# by lib.sh's expect), keeps its message on stderr and its exit status; the code is the
# ErrorCode's name, "usage" for a bad command line.
# Usage: errors_test.sh /path/to/imucal WORKDIR
set -u
IMUCAL="$1"
WORK="$2"
. "$(dirname "${BASH_SOURCE[0]}")/../cli/lib.sh"
cli_test_setup "$WORK"

"$IMUCAL" simulate --procedure six-position -o six.csv > /dev/null 2>&1 || bad "simulate a recording"
"$IMUCAL" simulate --procedure sequence --pose +z:8 -o still.csv > /dev/null 2>&1 \
  || bad "simulate a still recording"
printf 't,ax,ay,az\n0,0,0,1\n0.01,0,x,1\n' > badnum.csv

# error_is NAME CODE COMMAND: out.stdout is one error object with that code and command,
# whose message is also on stderr.
error_is() {
  python3 - "$2" "$3" <<'PY' && ok "$1" || bad "$1"
import json, sys
d = json.load(open("out.stdout"))
e = d["error"]
assert d["command"] == sys.argv[2] and e["code"] == sys.argv[1], d
assert e["message"] in open("out.stderr").read(), (e["message"], open("out.stderr").read())
PY
}

expect "a missing input: exit 1" 1 "no-such.csv" -- "$IMUCAL" stats --input no-such.csv --json
error_is "  ... code io, the message also on stderr" io stats
expect "a bad number: exit 1" 1 "badnum.csv:3:" -- "$IMUCAL" stats --input badnum.csv --json
error_is "  ... code parse" parse stats
expect "a bad --target: exit 1" 1 "--target" -- \
  "$IMUCAL" check-pose --input six.csv --target +w --json
error_is "  ... code invalid_argument" invalid_argument check-pose
expect "--output - with --json: exit 2" 2 "--output - and --json" -- \
  "$IMUCAL" calibrate --input six.csv --output - --json
error_is "  ... code usage (the command's own check)" usage calibrate
expect "an unknown option: exit 2" 2 "--frobnicate" -- "$IMUCAL" stats --input six.csv --frobnicate --json
error_is "  ... code usage (the command-line parser)" usage stats
expect "a missing required option: exit 2" 2 "--input" -- "$IMUCAL" monitor --json
error_is "  ... code usage, for monitor" usage monitor
expect "a missing calibration file: exit 1" 1 "nope.json" -- \
  "$IMUCAL" apply --input six.csv --calibration nope.json --output o.csv --json
error_is "  ... code io, for apply" io apply
[ ! -e o.csv ] && ok "  ... and nothing written" || bad "  ... and nothing written"
expect "a session on a recording of one pose: exit 1" 1 "session incomplete" -- \
  "$IMUCAL" session --method six-position --input still.csv --json --no-progress
python3 - <<'PY' && ok "  ... JSON lines ending with the error object" || bad "  ... JSON lines ending with the error object"
import json
lines = [json.loads(l) for l in open("out.stdout") if l.strip()]
assert lines and "error" in lines[-1] and all("error" not in l for l in lines[:-1]), lines[-1]
assert all(l["command"] == "session" for l in lines)
PY
# Without --json nothing goes to stdout.
expect "without --json: the message on stderr only" 1 "no-such.csv" -- "$IMUCAL" stats --input no-such.csv
[ ! -s out.stdout ] && ok "  ... stdout empty" || bad "  ... stdout empty"
cli_test_finish
