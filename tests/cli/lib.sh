# Shared helpers of the CLI test scripts (sourced, not run):
#   cli_test_setup WORKDIR        empty WORKDIR, cd into it, zero the counters
#   ok NAME / bad NAME            count a check (bad also shows the end of out.txt)
#   expect NAME CODE REGEX -- command...
#                                 run the command; pass when it exits with CODE and its
#                                 stdout+stderr (kept in out.txt) match the extended REGEX
#   cli_test_finish               print "N passed, M failed"; exit status 0 only with no failure

cli_test_setup() {
  rm -rf "$1" && mkdir -p "$1" && cd "$1" || exit 1
  passed=0
  failed=0
}

ok() { passed=$((passed + 1)); echo "ok   $1"; }
bad() { failed=$((failed + 1)); echo "FAIL $1"; [ -f out.txt ] && sed 's/^/     | /' out.txt | tail -30; }

expect() {
  local name="$1" code="$2" regex="$3"
  shift 4
  "$@" > out.txt 2>&1
  local rc=$?
  if [ "$rc" -ne "$code" ]; then bad "$name (exit $rc, expected $code)"; return; fi
  if ! grep -Eq -- "$regex" out.txt; then bad "$name (output lacks /$regex/)"; return; fi
  ok "$name"
}

cli_test_finish() {
  echo "$passed passed, $failed failed"
  [ "$failed" -eq 0 ]
}
