#!/usr/bin/env bash
# Installs the Debian 12 packages libimucal needs to build, test, benchmark and
# document itself. A no-op when everything is already present.
# Usage: cmake/install-deps.sh            (build + test + bench + docs)
#        cmake/install-deps.sh fuzz       (the same, plus clang and its libFuzzer and
#                                          sanitizer runtimes for tests/fuzz)
set -euo pipefail

packages=(
  build-essential
  cmake
  pkg-config
  libeigen3-dev
  libgtest-dev
  libgmock-dev
  libbenchmark-dev
  nlohmann-json3-dev
  libcli11-dev
  doxygen
  libjs-mathjax        # the API reference renders its formulas offline (cmake/ImucalDocs.cmake)
  clang-format         # .ci/format-check (Debian 12: clang-format 14)
  python3
  python3-numpy        # the Python package imucal (examples/python) and its tests
  python3-venv         # its install test (ctest python.package_install): a fresh venv,
  python3-pip          # pip install --no-index --no-build-isolation ./examples/python,
  python3-setuptools   # built offline with Debian's setuptools and wheel
  python3-wheel
  python3-jsonschema   # tests/schema: every JSON the tests produce against cmake/schema
  abigail-tools        # abidw/abidiff: the C ABI guard
  libsdbus-c++-dev     # the BLE example reader (examples/ble) talks to BlueZ over D-Bus
  dbus                 # a private dbus-daemon for the BLE reader's tests
  python3-dbus         # the fake BlueZ service of those tests
  python3-gi           # its GLib main loop
)
if [ "${1:-}" = "fuzz" ]; then
  # On Debian 12 clang-14 gets its runtimes (libclang_rt.fuzzer, asan, ubsan) only as a
  # recommendation (of libclang-common-14-dev),
  # which --no-install-recommends below leaves out.
  packages+=(clang libclang-rt-14-dev)
elif [ $# -gt 0 ]; then
  echo "install-deps: unknown argument '$1' (usage: $0 [fuzz])" >&2
  exit 2
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
