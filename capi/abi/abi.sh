#!/usr/bin/env bash
# The ABI guard of libimucal_c (see README.md in this folder).
#   abi.sh check  LIBRARY   compare a built libimucal_c.so with the committed dump; fails
#                           (exit 1) on an incompatible change, passes on none or additions
#   abi.sh update LIBRARY   regenerate the committed dump from a built libimucal_c.so
# Only the types and functions of the public header folder capi/include count.
set -u
here="$(cd "$(dirname "$0")" && pwd)"
# (the variables let tests/capi/abi_guard_selftest.sh run the same rules on a toy library)
headers="${IMUCAL_ABI_HEADERS:-$(cd "$here/../include" && pwd)}"
dump="${IMUCAL_ABI_DUMP:-$here/imucal_c.abi}"
mode="${1:-}"
lib="${2:-}"
if [ -z "$mode" ] || [ -z "$lib" ] || [ ! -f "$lib" ]; then
  echo "usage: abi.sh check|update path/to/libimucal_c.so" >&2
  exit 2
fi
case "$mode" in
  update)
    abidw --no-corpus-path --no-show-locs --headers-dir "$headers" --drop-private-types \
      --exported-interfaces-only --out-file "$dump.tmp" "$lib" || { echo "abidw failed" >&2; exit 1; }
    # no machine-specific paths in the committed file
    sed -e "s| path='[^']*/capi/src/| path='capi/src/|" -e "s| comp-dir-path='[^']*'||" "$dump.tmp" > "$dump"
    rm -f "$dump.tmp"
    echo "wrote $dump ($(grep -c '<function-decl' "$dump") functions)"
    ;;
  check)
    [ -f "$dump" ] || { echo "FAIL: no committed dump $dump (run abi.sh update)"; exit 1; }
    # (no --headers-dir2: the dump holds only the public types already, and without
    # locations in the dump libabigail would filter every change as "private")
    out="$(abidiff --no-show-locs --exported-interfaces-only --no-default-suppression \
      "$dump" "$lib" 2>&1)"
    rc=$?
    echo "$out"
    # abidiff exit status bits: 1 error, 2 usage error, 4 ABI change, 8 incompatible change.
    if [ $((rc & 3)) -ne 0 ]; then
      echo "FAIL: abidiff could not compare (status $rc)"
      exit 1
    fi
    if [ $((rc & 8)) -ne 0 ]; then
      echo "FAIL: incompatible change of the C ABI (a function or variable was removed)."
      echo "      Undo it, or bump the ABI deliberately: see capi/abi/README.md."
      exit 1
    fi
    if [ $((rc & 4)) -ne 0 ]; then
      # An ABI change passes only when it adds: new functions or variables, and fields
      # appended at the end of a struct (compatible by imucal.h's struct_size rule; abidiff
      # filters appended enumerators as harmless). Every other line of the report fails.
      if ! python3 - "$out" <<'PY'
import re, sys
ok = [r"Functions changes summary: 0 Removed,", r"Variables changes summary: 0 Removed,",
      r"\d+ Added (function|variable)s?:", r"\[A\] ", r"\d+ (function|variable)s? with some (indirect )?sub-type changes?:",
      r"\[C\] .* has some (indirect )?sub-type changes:", r"parameter \d+ of type .* has sub-type changes:",
      r"return type changed:", r"in pointed to type .*:", r"in unqualified underlying type .*:",
      r"underlying type .* changed:", r"\d+ data member insertions?:"]
old_size = None
bad = []
for line in sys.argv[1].splitlines():
    t = line.strip()
    if not t:
        continue
    m = re.fullmatch(r"type size changed from (\d+) to (\d+) \(in bits\)", t)
    if m:
        old_size = int(m.group(1))
        if int(m.group(2)) < old_size:
            bad.append(t)
        continue
    m = re.fullmatch(r"'.*', at offset (\d+) \(in bits\)", t)
    if m:
        if old_size is None or int(m.group(1)) < old_size:
            bad.append(t + "  <- not appended at the end")
        continue
    if not any(re.match(p, t) for p in ok):
        bad.append(t)
for b in bad:
    print("incompatible:", b)
sys.exit(1 if bad else 0)
PY
      then
        echo "FAIL: incompatible change of the C ABI against capi/abi/imucal_c.abi (lines above)."
        echo "      Undo it, or bump the ABI deliberately: see capi/abi/README.md."
        exit 1
      fi
      echo "compatible ABI change (additions only); 'capi/abi/abi.sh update' records them"
    else
      echo "ABI unchanged"
    fi
    echo "1 passed, 0 failed"
    ;;
  *)
    echo "usage: abi.sh check|update path/to/libimucal_c.so" >&2
    exit 2
    ;;
esac
