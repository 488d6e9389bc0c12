#!/usr/bin/env bash
# Installs the build tree into a staging prefix and builds + runs the consumer projects against
# it, each the usual way a user would:
#   1. find_package(imucal) in a C and C++ project (C++ API and C API);
#   2. find_package(imucal) in a C-only project (project(... LANGUAGES C)): a static imucal::capi
#      must bring its C++ runtime itself;
#   3. a C program with pkg-config --cflags --libs (what a Makefile writes): a static-only
#      install lists the C++ runtime in Libs;
#   4. the same with pkg-config --static --libs.
# Usage: run_consumers.sh BUILD_DIR WORK_DIR
set -euo pipefail
build="$1"
work="$2"
here="$(cd "$(dirname "$0")" && pwd)"
rm -rf "$work" && mkdir -p "$work"
stage="$work/stage"
cmake --install "$build" --prefix "$stage" > "$work/install.log"
if ls "$stage"/lib*/libimucal_c.so* > /dev/null 2>&1; then kind=shared; else kind=static; fi
echo "installed: $kind libimucal_c in $stage"
export LD_LIBRARY_PATH="$stage/lib:${LD_LIBRARY_PATH:-}"
passed=0

# Runs a step; on failure prints its log and stops.
step() {
  local log="$1"
  shift
  if ! "$@" >> "$log" 2>&1; then
    echo "FAILED: $*" >&2
    cat "$log" >&2
    exit 1
  fi
}

echo "--- find_package consumer (C and C++)"
step "$work/fp.log" cmake -S "$here/find_package" -B "$work/fp" -DCMAKE_PREFIX_PATH="$stage" \
  -DCMAKE_BUILD_TYPE=Release
step "$work/fp.log" cmake --build "$work/fp" -j2
"$work/fp/consumer_cpp"
"$work/fp/consumer_c"
passed=$((passed + 1))

echo "--- find_package consumer (project LANGUAGES C)"
step "$work/fpc.log" cmake -S "$here/find_package_c" -B "$work/fpc" -DCMAKE_PREFIX_PATH="$stage" \
  -DCMAKE_BUILD_TYPE=Release
step "$work/fpc.log" cmake --build "$work/fpc" -j2 --verbose
"$work/fpc/consumer_c_only"
passed=$((passed + 1))

echo "--- pkg-config consumer (C): cc \$(pkg-config --cflags --libs imucal)"
export PKG_CONFIG_PATH="$stage/lib/pkgconfig"
pkg-config --exists imucal
echo "pkg-config --libs imucal: $(pkg-config --libs imucal)"
step "$work/pc.log" cc -std=c99 -Wall -Wextra -o "$work/pc_consumer" "$here/pkgconfig/main.c" \
  $(pkg-config --cflags --libs imucal)
"$work/pc_consumer"
passed=$((passed + 1))

echo "--- pkg-config consumer (C): cc \$(pkg-config --cflags --static --libs imucal)"
step "$work/pcs.log" cc -std=c99 -Wall -Wextra -o "$work/pc_static_consumer" \
  "$here/pkgconfig/main.c" $(pkg-config --cflags imucal) $(pkg-config --static --libs imucal)
"$work/pc_static_consumer"
passed=$((passed + 1))

echo "consumers ($kind install): $passed passed, 0 failed"
