#!/usr/bin/env bash
# ctest python.package_install: the imucal Python package installs like a user installs it, with
# no package index, and works outside the source tree.
#  1. a venv made with `python3 -m venv --system-site-packages` (numpy, setuptools and wheel come
#     from Debian's python3-numpy, python3-setuptools and python3-wheel);
#  2. `pip install --no-index --no-build-isolation` of a copy of examples/python (pip builds in the
#     source directory; the copy keeps the checkout clean) with the built libimucal_c bundled
#     (IMUCAL_C_LIBRARY_BUNDLE, examples/python/setup.py);
#  3. in a fresh process, cwd outside the source and build trees, without PYTHONPATH and
#     IMUCAL_C_LIBRARY: `import imucal` loads the installed package and its bundled library and
#     runs a real calibration; then the package's unit tests run against the installed package;
#  4. reinstalled without the bundled copy: the system loader finds the library through
#     LD_LIBRARY_PATH, and without it `import imucal` is an ImportError naming what was tried.
# Usage: package_install.sh PYTHON SOURCE_DIR LIBIMUCAL_C WORK_DIR [IMUCAL_CLI]
set -euo pipefail
py=$1 src=$(realpath "$2") lib=$(realpath "$3") work=$4 cli=${5:-}
for m in venv ensurepip setuptools wheel numpy; do
  if ! "$py" -c "import $m" 2>/dev/null; then
    echo "python.package_install: $py lacks the module $m: run cmake/install-deps.sh" \
         "(python3-venv, python3-setuptools, python3-wheel, python3-pip, python3-numpy)" >&2
    exit 1
  fi
done
rm -rf "$work"
mkdir -p "$work/run"
echo "--- venv: $py -m venv --system-site-packages $work/venv"
"$py" -m venv --system-site-packages "$work/venv"
vpy=$work/venv/bin/python
cp -r "$src/examples/python" "$work/pkgsrc"
rm -rf "$work/pkgsrc/build" "$work/pkgsrc"/src/*.egg-info
echo "--- pip install --no-index --no-build-isolation (bundling $lib)"
(cd "$work/run" && env -u PYTHONPATH -u IMUCAL_C_LIBRARY -u PIP_FIND_LINKS PIP_CONFIG_FILE=/dev/null \
  IMUCAL_C_LIBRARY_BUNDLE="$lib" "$vpy" -m pip install --no-index --no-build-isolation \
  --no-cache-dir --disable-pip-version-check "$work/pkgsrc")
# A fresh process outside both trees, with nothing pointing at them.
run() { (cd "$work/run" && env -u PYTHONPATH -u IMUCAL_C_LIBRARY -u IMUCAL_SOURCE_DIR \
  PYTHONNOUSERSITE=1 PYTHONDONTWRITEBYTECODE=1 "$@"); }
echo "--- import imucal and calibrate in a fresh process"
run "$vpy" - "$work/venv" <<'PY'
import os, sys
import numpy as np
import imucal
venv = os.path.realpath(sys.argv[1])
where = os.path.realpath(imucal.__file__)
assert where.startswith(venv + os.sep), "imucal imported from %s, not the venv %s" % (where, venv)
lib = os.path.realpath(imucal.library_path())
assert lib == os.path.realpath(os.path.join(os.path.dirname(where), "libimucal_c.so")), lib
# Six still poses of an affine sensor raw = F u + b: the six-position fit recovers S = F^-1, b.
F = np.array([[1.02, 0.01, -0.02], [0.005, 0.98, 0.015], [-0.01, 0.02, 1.01]])
b = np.array([0.03, -0.02, 0.05])
ups = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
fit = imucal.SixPosition.from_means(ups @ F.T + b)
cal = fit.calibration()
err_S = np.abs(cal.S - np.linalg.inv(F)).max()
err_b = np.abs(cal.b - b).max()
assert err_S < 1e-12 and err_b < 1e-12, (err_S, err_b)
out = cal.apply(ups @ F.T + b)
assert out.shape == (6, 3) and out.dtype == np.float64 and np.abs(out - ups).max() < 1e-12
print("imucal %s from %s, library %s: six-position |dS| %.1e, |db| %.1e"
      % (imucal.version(), where, lib, err_S, err_b))
PY
echo "--- unit tests against the installed package"
cp -r "$src/examples/python/tests" "$work/tests"
(cd "$work/tests" && env -u PYTHONPATH -u IMUCAL_C_LIBRARY -u IMUCAL_SOURCE_DIR PYTHONNOUSERSITE=1 \
  PYTHONDONTWRITEBYTECODE=1 IMUCAL_EXPECT_INSTALLED="$work/venv" IMUCAL_CLI="$cli" \
  "$vpy" -m unittest -v test_imucal test_package)
echo "--- without a bundled copy: the system loader, else an ImportError naming what was tried"
(cd "$work/run" && env -u PYTHONPATH -u IMUCAL_C_LIBRARY -u IMUCAL_C_LIBRARY_BUNDLE -u PIP_FIND_LINKS \
  PIP_CONFIG_FILE=/dev/null "$vpy" -m pip install -q --no-index --no-build-isolation --no-cache-dir \
  --disable-pip-version-check --force-reinstall --no-deps "$work/pkgsrc")
if /sbin/ldconfig -p 2>/dev/null | grep -q libimucal_c; then
  echo "(a libimucal_c is installed system-wide: the ImportError case is not checked)"
else
  if run env LD_LIBRARY_PATH= "$vpy" -c "import imucal" 2> "$work/import_error.txt"; then
    echo "python.package_install: import imucal worked without any libimucal_c" >&2; exit 1
  fi
  grep -q "ImportError: imucal: libimucal_c .* could not be loaded; tried:" "$work/import_error.txt"
  grep -q "not bundled; build with IMUCAL_C_LIBRARY_BUNDLE" "$work/import_error.txt"
  grep -q "the system loader (libimucal_c.so.1)" "$work/import_error.txt"
fi
run env LD_LIBRARY_PATH="$(dirname "$3")" "$vpy" -c \
  "import imucal; print('system loader:', imucal.library_path()); assert 'system loader' in imucal._lib.found_by"
echo "python.package_install: ok"
