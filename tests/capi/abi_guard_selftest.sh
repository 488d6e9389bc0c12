#!/usr/bin/env bash
# Self-test of the ABI guard's rules (capi/abi/abi.sh with capi/abi/imucal_c.suppr) on a toy
# C library built in the style of imucal.h: compatible changes (an appended struct field, an
# appended enumerator, a new function) must pass; incompatible ones (a field inserted in the
# middle, a removed function, a changed parameter) must fail.
# Usage: abi_guard_selftest.sh ABI_SH WORK_DIR
set -u
abi="$1"
work="$2"
rm -rf "$work" && mkdir -p "$work/inc"
pass=0
fail=0

build() {  # build NAME HEADER_BODY SOURCE_BODY
  mkdir -p "$work/$1/inc"
  printf '%s\n' "$2" > "$work/$1/inc/toy.h"
  printf '#include "toy.h"\n%s\n' "$3" > "$work/$1/toy.c"
  cc -g -O2 -shared -fPIC -I"$work/$1/inc" -Wl,-soname,libtoy.so.1 -o "$work/$1/libtoy.so" "$work/$1/toy.c"
}

base_h='typedef enum toy_status { TOY_OK = 0, TOY_ERR = 1 } toy_status;
typedef struct toy_opts { unsigned long struct_size; double a; double b; } toy_opts;
toy_status toy_run(const toy_opts* o, double* out);
toy_status toy_other(int x);'
base_c='toy_status toy_run(const toy_opts* o, double* out) { *out = o->a + o->b; return TOY_OK; }
toy_status toy_other(int x) { return x ? TOY_ERR : TOY_OK; }'
build v1 "$base_h" "$base_c"
IMUCAL_ABI_HEADERS="$work/v1/inc" IMUCAL_ABI_DUMP="$work/v1.abi" bash "$abi" update "$work/v1/libtoy.so" > /dev/null

expect() {  # expect pass|fail NAME HEADER SOURCE
  build "$2" "$3" "$4"
  IMUCAL_ABI_HEADERS="$work/$2/inc" IMUCAL_ABI_DUMP="$work/v1.abi" bash "$abi" check "$work/$2/libtoy.so" > "$work/$2.log" 2>&1
  local rc=$?
  if { [ "$1" = pass ] && [ $rc -eq 0 ]; } || { [ "$1" = fail ] && [ $rc -ne 0 ]; }; then
    pass=$((pass + 1))
  else
    fail=$((fail + 1))
    echo "FAIL: $2 should $1 (exit $rc):"
    cat "$work/$2.log"
  fi
}

expect pass unchanged "$base_h" "$base_c"
expect pass appended \
'typedef enum toy_status { TOY_OK = 0, TOY_ERR = 1, TOY_ERR2 = 2 } toy_status;
typedef struct toy_opts { unsigned long struct_size; double a; double b; double c; } toy_opts;
toy_status toy_run(const toy_opts* o, double* out);
toy_status toy_other(int x);
toy_status toy_new(void);' \
"$base_c
toy_status toy_new(void) { return TOY_ERR2; }"
expect fail inserted_in_middle \
'typedef enum toy_status { TOY_OK = 0, TOY_ERR = 1 } toy_status;
typedef struct toy_opts { unsigned long struct_size; double c; double a; double b; } toy_opts;
toy_status toy_run(const toy_opts* o, double* out);
toy_status toy_other(int x);' "$base_c"
expect fail removed_function \
'typedef enum toy_status { TOY_OK = 0, TOY_ERR = 1 } toy_status;
typedef struct toy_opts { unsigned long struct_size; double a; double b; } toy_opts;
toy_status toy_run(const toy_opts* o, double* out);' \
'toy_status toy_run(const toy_opts* o, double* out) { *out = o->a + o->b; return TOY_OK; }'
expect fail changed_parameter \
'typedef enum toy_status { TOY_OK = 0, TOY_ERR = 1 } toy_status;
typedef struct toy_opts { unsigned long struct_size; double a; double b; } toy_opts;
toy_status toy_run(const toy_opts* o, double* out);
toy_status toy_other(double x);' \
'toy_status toy_run(const toy_opts* o, double* out) { *out = o->a + o->b; return TOY_OK; }
toy_status toy_other(double x) { return x > 0 ? TOY_ERR : TOY_OK; }'
expect fail renumbered_enum \
'typedef enum toy_status { TOY_OK = 0, TOY_ERR = 2 } toy_status;
typedef struct toy_opts { unsigned long struct_size; double a; double b; } toy_opts;
toy_status toy_run(const toy_opts* o, double* out);
toy_status toy_other(int x);' "$base_c"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
