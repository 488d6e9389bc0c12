"""Compatibility shim: the binding moved to the package src/imucal (pip install ./examples/python).

Code that put examples/python on sys.path (PYTHONPATH=examples/python) and ran `import imucal`
keeps working: this module puts src/ first on sys.path and replaces itself by the package.
Installed users do not see this file (the package is installed, not this shim).
"""
import os as _os
import sys as _sys

_src = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "src")
if _src in _sys.path:
    _sys.path.remove(_src)
_sys.path.insert(0, _src)
del _sys.modules[__name__]
import imucal as _package  # noqa: E402  (the package in src/)

_sys.modules[__name__] = _package
