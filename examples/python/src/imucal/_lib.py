"""Locating and loading the shared C library libimucal_c (ctypes).

The library is looked for in this order; the first that loads is used:

1. the path in the environment variable ``IMUCAL_C_LIBRARY`` (when it is set, nothing else is
   tried: a wrong path is an error rather than a silent fallback to another copy);
2. a copy bundled into the package when it was built (``imucal/libimucal_c.so``, copied from
   the file named by ``IMUCAL_C_LIBRARY_BUNDLE`` at build time, see setup.py);
3. the system's dynamic loader: ``libimucal_c.so.1``, ``libimucal_c.so`` and
   ``ctypes.util.find_library("imucal_c")`` (LD_LIBRARY_PATH, ld.so.cache, e.g. after
   ``cmake --install`` with IMUCAL_BUILD_SHARED_C into a system prefix).

When none loads, importing imucal raises ImportError listing every place tried and why it
failed.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
from typing import List, Optional, Tuple

#: The environment variable naming the library to load (a path).
LIBRARY_ENV = "IMUCAL_C_LIBRARY"
#: The environment variable naming, at build time, the library to bundle into the package.
BUNDLE_ENV = "IMUCAL_C_LIBRARY_BUNDLE"
#: The file name of the bundled copy inside the package directory.
BUNDLED_NAME = "libimucal_c.so"
#: The names given to the system's dynamic loader, in order (the soname first).
SYSTEM_NAMES = ("libimucal_c.so.1", "libimucal_c.so")


def bundled_path() -> str:
    """The path a bundled copy of libimucal_c has in this package (it may not exist)."""
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), BUNDLED_NAME)


def _candidates() -> List[Tuple[str, str]]:
    """The (how it was found, name or path) pairs to try, in order."""
    env = os.environ.get(LIBRARY_ENV)
    if env:
        return [("%s=%s" % (LIBRARY_ENV, env), env)]
    out = []
    b = bundled_path()
    if os.path.exists(b):
        out.append(("the copy bundled into the package (%s)" % b, b))
    else:
        out.append(("the copy bundled into the package (%s: not bundled; build with %s=<path to "
                    "libimucal_c.so>)" % (b, BUNDLE_ENV), ""))
    for name in SYSTEM_NAMES:
        out.append(("the system loader (%s)" % name, name))
    found = ctypes.util.find_library("imucal_c")
    if found and found not in SYSTEM_NAMES:
        out.append(("ctypes.util.find_library('imucal_c') (%s)" % found, found))
    elif not found:
        out.append(("ctypes.util.find_library('imucal_c') (found nothing)", ""))
    return out


def load() -> Tuple[ctypes.CDLL, str]:
    """Loads libimucal_c. Returns (the library, how it was found). Raises ImportError naming
    every place tried and why each failed."""
    tried = []
    for how, name in _candidates():
        if not name:
            tried.append(how)
            continue
        try:
            lib = ctypes.CDLL(name)
        except OSError as e:
            tried.append("%s: %s" % (how, e))
            continue
        if not hasattr(lib, "imucal_version_string"):
            tried.append("%s: not libimucal_c (no imucal_version_string)" % how)
            continue
        return lib, how
    raise ImportError("imucal: libimucal_c (the shared C library of libimucal) could not be "
                      "loaded; tried:\n  - " + "\n  - ".join(tried) +
                      "\nSet %s to the path of libimucal_c.so, reinstall the package with %s set "
                      "at build time, or install libimucal_c where the dynamic loader finds it."
                      % (LIBRARY_ENV, BUNDLE_ENV))


lib: ctypes.CDLL
found_by: str
lib, found_by = load()


def library_path() -> Optional[str]:
    """The file of the loaded library (from the dynamic loader's map), or None if unknown."""
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as f:
            for line in f:
                p = line.split(None, 5)
                if len(p) == 6 and os.path.basename(p[5].strip()).startswith("libimucal_c.so"):
                    return p[5].strip()
    except OSError:
        pass
    return lib._name if os.path.sep in lib._name else None
