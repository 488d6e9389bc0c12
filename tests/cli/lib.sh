# Shared helpers of the CLI test scripts (sourced, not run):
#   cli_test_setup WORKDIR        empty WORKDIR, cd into it, zero the counters
#   ok NAME / bad NAME            count a check (bad also shows the end of out.txt)
#   expect NAME CODE REGEX -- command...
#                                 run the command; pass when it exits with CODE and its
#                                 stdout+stderr (kept in out.txt: stdout, then stderr) match
#                                 the extended REGEX. A run of "$IMUCAL" with --json must
#                                 also print on stdout JSON that validates against its schema
#                                 (cmake/schema, tests/schema/validate.py): an "error" object
#                                 when it fails; a --model it accepted must be a valid
#                                 placement model.
#   cli_test_finish               validate every --json output and calibration file left in
#                                 WORKDIR (validate.py scan); print "N passed, M failed";
#                                 exit status 0 only with no failure

SCHEMA_VALIDATE="$(cd "$(dirname "${BASH_SOURCE[0]}")/../schema" && pwd)/validate.py"

cli_test_setup() {
  rm -rf "$1" && mkdir -p "$1" && cd "$1" || exit 1
  CLI_TEST_WORK="$(pwd)"
  passed=0
  failed=0
}

ok() { passed=$((passed + 1)); echo "ok   $1"; }
bad() { failed=$((failed + 1)); echo "FAIL $1"; [ -f out.txt ] && sed 's/^/     | /' out.txt | tail -30; }

# schema_check RC command... : the schema checks of one run of "$IMUCAL" (see expect).
schema_check() {
  local rc="$1"
  shift
  [ "$1" = "${IMUCAL:-}" ] || return 0
  local json=0 help=0 stdout_csv=0 prev="" model="" arg  # stdout_csv: --output -
  for arg in "$@"; do
    case "$arg" in
      --json) json=1 ;;
      --help | -h) help=1 ;;
    esac
    [ "$prev" = "--output" ] && [ "$arg" = "-" ] && stdout_csv=1
    [ "$prev" = "--model" ] && model="$arg"
    prev="$arg"
  done
  local cmd="${2:-}"
  case "$cmd" in -* | "") cmd="" ;; esac
  if [ -n "$model" ] && [ -f "$model" ] && { [ "$rc" -eq 0 ] || [ "$rc" -eq 3 ]; }; then
    python3 "$SCHEMA_VALIDATE" placement "$model" 2> schema.txt || return 1
  fi
  [ "$json" -eq 1 ] && [ "$help" -eq 0 ] || return 0
  # apply/session --output - --json: stdout is the CSV or the calibration, the JSON goes to
  # stderr (calibrate, demo and noise refuse the combination: a usage error object on stdout)
  case "$cmd" in apply | session) [ "$stdout_csv" -eq 1 ] && return 0 ;; esac
  local expect_error=--error
  { [ "$rc" -eq 0 ] || [ "$rc" -eq 3 ]; } && expect_error=--no-error
  python3 "$SCHEMA_VALIDATE" output out.stdout ${cmd:+--command "$cmd"} "$expect_error" \
    2> schema.txt
}

expect() {
  local name="$1" code="$2" regex="$3"
  shift 4
  "$@" > out.stdout 2> out.stderr
  local rc=$?
  cat out.stdout out.stderr > out.txt
  if [ "$rc" -ne "$code" ]; then bad "$name (exit $rc, expected $code)"; return; fi
  if ! grep -Eq -- "$regex" out.txt; then bad "$name (output lacks /$regex/)"; return; fi
  if ! schema_check "$rc" "$@"; then
    bad "$name (JSON schema)"
    sed 's/^/     | schema: /' schema.txt | head -20
    return
  fi
  ok "$name"
}

cli_test_finish() {
  if python3 "$SCHEMA_VALIDATE" scan "${CLI_TEST_WORK:-.}" --imucal "${IMUCAL:-imucal}" \
    > schema.txt 2>&1; then
    cat schema.txt
  else
    bad "every --json output and calibration file in the work directory validates"
    sed 's/^/     | schema: /' schema.txt | head -40
  fi
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ]
}
