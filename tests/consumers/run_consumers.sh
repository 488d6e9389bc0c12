#!/usr/bin/env bash
# Installs the build tree into a staging prefix and builds + runs the consumer projects against
# it, each the usual way a user would:
#   1. find_package(imucal) in a C and C++ project (C++ API and C API);
#   2. find_package(imucal) in a C-only project (project(... LANGUAGES C)): a static imucal::capi
#      must bring its C++ runtime itself;
#   3. a C program with pkg-config --cflags --libs (what a Makefile writes): a static-only
#      install lists the C++ runtime in Libs;
#   4. the same with pkg-config --static --libs.
# With a third argument, one consumer that asks for C++14 instead (ctest packaging.cxx14_*):
#   cxx14_cmake: a CMake project with CMAKE_CXX_STANDARD 14 linking imucal::imucal builds
#                (imucal::imucal requires cxx_std_17, which raises it to C++17) and runs;
#   cxx14_guard: c++ -std=c++14 $(pkg-config --cflags imucal) on a file including
#                <imucal/imucal.hpp> fails, and its first error is the library's "needs C++17"
#                message (include/imucal/result.hpp), not one from <variant> or <optional>
#                (the C++ compiler: $CXX, else c++).
# With the third argument fetchcontent, libimucal is built inside a consumer
# (tests/consumers/subproject; BUILD_DIR is then not used) with FetchContent from an archive of
# its git-tracked files (what a release tarball or a git URL gives FetchContent; MakeAvailable
# adds it with add_subdirectory, so this is also the add_subdirectory case). The consumer sets
# no build type and checks that libimucal leaves it unset and adds no targets or install rules
# of its own.
# Usage: run_consumers.sh BUILD_DIR WORK_DIR [cxx14_cmake|cxx14_guard|fetchcontent]
set -euo pipefail
build="$1"
work="$2"
mode="${3:-all}"
case "$mode" in
  all | cxx14_cmake | cxx14_guard | fetchcontent) ;;
  *)
    echo "usage: $0 BUILD_DIR WORK_DIR [cxx14_cmake|cxx14_guard|fetchcontent]" >&2
    exit 2
    ;;
esac
here="$(cd "$(dirname "$0")" && pwd)"
rm -rf "$work" && mkdir -p "$work"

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

if [ "$mode" = fetchcontent ]; then
  src="$(cd "$here/../.." && pwd)"
  # the tracked files (a clean clone's tree), else the tree without build folders
  if git -C "$src" rev-parse --is-inside-work-tree > /dev/null 2>&1; then
    (cd "$src" && git ls-files -z --cached --others --exclude-standard |
      while IFS= read -r -d '' f; do if [ -e "$f" ]; then printf '%s\0' "$f"; fi; done |
      tar --null -T - -czf "$work/libimucal.tar.gz" --transform 's,^,libimucal/,')
  else
    tar -C "$(dirname "$src")" --exclude='build*' -czf "$work/libimucal.tar.gz" "$(basename "$src")"
  fi
  source_arg="-DIMUCAL_FETCH_URL=$work/libimucal.tar.gz"
  echo "--- $mode consumer (no build type set by the consumer)"
  step "$work/sub.log" cmake -S "$here/subproject" -B "$work/sub" "$source_arg"
  step "$work/sub.log" cmake --build "$work/sub" -j2
  "$work/sub/consumer_cpp"
  "$work/sub/consumer_c"
  # the consumer's install holds its own programs and nothing of libimucal
  step "$work/sub.log" cmake --install "$work/sub" --prefix "$work/sub-stage"
  if [ -e "$work/sub-stage/include/imucal" ] || ls "$work"/sub-stage/lib*/libimucal* > /dev/null 2>&1; then
    echo "FAILED: installing the consumer installed libimucal (IMUCAL_INSTALL defaults to OFF in a subproject)" >&2
    find "$work/sub-stage" >&2
    exit 1
  fi
  echo "$mode consumer: built, ran, installs only its own programs"
  exit 0
fi
stage="$work/stage"
cmake --install "$build" --prefix "$stage" > "$work/install.log"
if ls "$stage"/lib*/libimucal.so* > /dev/null 2>&1; then kind=shared; else kind=static; fi
echo "installed: $kind libimucal_c in $stage"
export LD_LIBRARY_PATH="$stage/lib:${LD_LIBRARY_PATH:-}"
export PKG_CONFIG_PATH="$stage/lib/pkgconfig"
passed=0


if [ "$mode" = cxx14_cmake ]; then
  echo "--- find_package consumer asking for C++14 (CMAKE_CXX_STANDARD 14)"
  step "$work/fp14.log" cmake -S "$here/find_package_cxx14" -B "$work/fp14" \
    -DCMAKE_PREFIX_PATH="$stage" -DCMAKE_BUILD_TYPE=Release
  step "$work/fp14.log" cmake --build "$work/fp14" -j2 --verbose
  # It compiled, so as C++17 or later (in C++14 result.hpp stops with #error): -std=c++17 or
  # gnu++17 on its compile line, or none where that is the compiler's default (CMP0128).
  line="$(grep -E -e '-c [^ ]*find_package/main\.cpp' "$work/fp14.log" || true)"
  echo "main.cpp compiled with: $(grep -oE -e '-std=[a-z+0-9]+' <<< "$line" || echo "the compiler's default standard")"
  "$work/fp14/consumer_cxx14"
  exit 0
fi

if [ "$mode" = cxx14_guard ]; then
  echo "--- pkg-config consumer (C++): c++ -std=c++14 \$(pkg-config --cflags imucal)"
  printf '#include <imucal/imucal.hpp>\nint main() { return 0; }\n' > "$work/main14.cpp"
  # shellcheck disable=SC2046
  if "${CXX:-c++}" -std=c++14 -fsyntax-only $(pkg-config --cflags imucal) "$work/main14.cpp" \
       > "$work/guard.log" 2>&1; then
    echo "FAILED: <imucal/imucal.hpp> compiles with -std=c++14" >&2
    exit 1
  fi
  first="$(grep -m1 'error:' "$work/guard.log" || true)"
  echo "first error: $first"
  if ! grep -q 'libimucal needs C++17 or later' <<< "$first"; then
    echo "FAILED: the first error of a -std=c++14 build is not the library's message:" >&2
    head -20 "$work/guard.log" >&2
    exit 1
  fi
  exit 0
fi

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

echo "--- the installed tools, licence and README"
for tool in imucal imucal-ble; do
  if [ ! -x "$stage/bin/$tool" ]; then
    echo "FAILED: $stage/bin/$tool is not installed" >&2
    exit 1
  fi
  "$stage/bin/$tool" --help > "$work/$tool-help.txt"
done
"$stage/bin/imucal" --version
for f in LICENSE README.md; do
  if [ ! -s "$stage/share/doc/imucal/$f" ]; then
    echo "FAILED: $stage/share/doc/imucal/$f is not installed" >&2
    exit 1
  fi
done
passed=$((passed + 1))

if ls "$stage"/lib*/libimucal_c.a > /dev/null 2>&1; then
  echo "--- the shared libimucal_c beside the static one (imucal::capi_shared)"
  if ! ls "$stage"/lib*/libimucal_c.so.* > /dev/null 2>&1; then
    echo "FAILED: a static install without the shared libimucal_c (IMUCAL_BUILD_SHARED_C)" >&2
    exit 1
  fi
  step "$work/fps.log" cmake -S "$here/find_package_shared_c" -B "$work/fps" \
    -DCMAKE_PREFIX_PATH="$stage" -DCMAKE_BUILD_TYPE=Release
  step "$work/fps.log" cmake --build "$work/fps" -j2
  # it runs against the installed shared library (not a static copy)
  ldd "$work/fps/consumer_shared_c" > "$work/fps/ldd.txt"
  if ! grep -q "libimucal_c\.so.* => $stage/" "$work/fps/ldd.txt"; then
    echo "FAILED: consumer_shared_c does not load the installed libimucal_c.so" >&2
    cat "$work/fps/ldd.txt" >&2
    exit 1
  fi
  "$work/fps/consumer_shared_c"
  passed=$((passed + 1))
fi

echo "consumers ($kind install): $passed passed, 0 failed"
