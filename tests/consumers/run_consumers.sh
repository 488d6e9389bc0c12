#!/usr/bin/env bash
# Installs the build tree into a staging prefix and builds + runs the two consumer projects
# against it: one with find_package(imucal) (C++ and C), one in C with pkg-config.
# Usage: run_consumers.sh BUILD_DIR WORK_DIR
set -euo pipefail
build="$1"
work="$2"
here="$(cd "$(dirname "$0")" && pwd)"
rm -rf "$work" && mkdir -p "$work"
stage="$work/stage"
cmake --install "$build" --prefix "$stage" > "$work/install.log"

echo "--- find_package consumer"
cmake -S "$here/find_package" -B "$work/fp" -DCMAKE_PREFIX_PATH="$stage" -DCMAKE_BUILD_TYPE=Release > "$work/fp.log"
cmake --build "$work/fp" -j2 >> "$work/fp.log"
LD_LIBRARY_PATH="$stage/lib:${LD_LIBRARY_PATH:-}" "$work/fp/consumer_cpp"
LD_LIBRARY_PATH="$stage/lib:${LD_LIBRARY_PATH:-}" "$work/fp/consumer_c"

echo "--- pkg-config consumer (C)"
export PKG_CONFIG_PATH="$stage/lib/pkgconfig"
pkg-config --exists imucal
# --static: a static libimucal_c needs libstdc++ (Libs.private); harmless for a shared one.
cc -std=c99 -Wall -Wextra -o "$work/pc_consumer" "$here/pkgconfig/main.c" \
  $(pkg-config --cflags imucal) $(pkg-config --static --libs imucal)
LD_LIBRARY_PATH="$stage/lib:${LD_LIBRARY_PATH:-}" "$work/pc_consumer"
echo "consumers: 2 passed, 0 failed"
