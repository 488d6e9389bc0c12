#!/usr/bin/env bash
# Checks that the bad-argument sweep (test_capi_bad_args.c) calls every function imucal.h
# declares, so a new function cannot skip the sweep. Usage: sweep_covers_api.sh HEADER SWEEP
set -u
header="$1"
sweep="$2"
pass=0
fail=0
# every declared function: the identifier before the "(" of each IMUCAL_C_API declaration
names=$(tr '\n' ' ' < "$header" | grep -o 'IMUCAL_C_API [^(;]*(' | grep -o 'imucal_[a-z0-9_]*($' | tr -d '(' | sort -u)
for fn in $names; do
  if grep -q "\b$fn(" "$sweep"; then
    pass=$((pass + 1))
  else
    echo "FAIL: $fn is not called by $(basename "$sweep")"
    fail=$((fail + 1))
  fi
done
echo "$pass passed, $fail failed"
[ "$pass" -ge 80 ] || { echo "FAIL: only $pass functions found in $header"; exit 1; }
[ "$fail" -eq 0 ]
