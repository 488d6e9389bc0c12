"""Calibration files with several blocks (accelerometer, gyroscope, magnetometer).

The C API saves one block per file (imucal_calibration_save_json) and loads one block at a time
(imucal_calibration_load). save_calibration_file() writes all the blocks of a sensor into one
imucal JSON file: each block is formatted by the C library (its save_json, so the numbers and
keys are the library's own), the blocks are joined into one file with the optional "units"
and the gyroscope's "g_sensitivity" of the schema (imucal/calibration_io.hpp), and the joined
file is read back block by block through the C API before it replaces `path` atomically (an
existing file is either replaced whole, or left untouched when anything fails).
load_calibration_file() reads every block of such a file.
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from typing import Any, Dict, Optional, Union

import numpy as np
import numpy.typing as npt

from ._core import (TRIAD_ACCELEROMETER, TRIAD_GYROSCOPE, TRIAD_MAGNETOMETER, Calibration,
                    PathLike)
from .errors import InvalidArgumentError, IoError, OutOfRangeError

__all__ = ["CalibrationBlock", "save_calibration_file", "load_calibration_file", "BLOCK_NAMES"]

#: The block names of a calibration file, by triad.
BLOCK_NAMES = {TRIAD_ACCELEROMETER: "accelerometer", TRIAD_GYROSCOPE: "gyroscope",
               TRIAD_MAGNETOMETER: "magnetometer"}


@dataclass
class CalibrationBlock:
    """One block of a calibration file: calibrated = S (raw - b) (`calibration`), the
    reference magnitude `gravity` of the calibrated output at rest, the `method` that produced
    it, the units of the raw input and of the calibrated output ("" = not stated) and, for the
    gyroscope only, `g_sensitivity` (3 x 3, Ferraris' K_ga) or None."""

    calibration: Calibration
    gravity: float = 1.0
    method: str = ""
    input_unit: str = ""
    output_unit: str = ""
    g_sensitivity: Optional[npt.NDArray[np.float64]] = None


BlockArg = Union[Calibration, CalibrationBlock, None]


def _block(name: str, b: BlockArg) -> Optional[CalibrationBlock]:
    if b is None:
        return None
    if isinstance(b, Calibration):
        return CalibrationBlock(b)
    if not isinstance(b, CalibrationBlock) or not isinstance(b.calibration, Calibration):
        raise InvalidArgumentError(1, "%s must be an imucal.Calibration or imucal.CalibrationBlock, "
                                   "not %s" % (name, type(b).__name__))
    return b


def save_calibration_file(path: PathLike, accelerometer: BlockArg = None,
                          gyroscope: BlockArg = None, magnetometer: BlockArg = None) -> None:
    """Saves up to three blocks in one imucal JSON calibration file, atomically.

    Each block is an imucal.Calibration (gravity 1, no method, no units) or an
    imucal.CalibrationBlock. At least one block is needed; a gyroscope g_sensitivity needs the
    accelerometer block (it is applied to the accelerometer's calibrated output). Raises
    InvalidArgumentError for bad blocks (naming the block and field), IoError (an OSError)
    when the file cannot be written; `path` is then left as it was."""
    blocks = {TRIAD_ACCELEROMETER: _block("accelerometer", accelerometer),
              TRIAD_GYROSCOPE: _block("gyroscope", gyroscope),
              TRIAD_MAGNETOMETER: _block("magnetometer", magnetometer)}
    if all(b is None for b in blocks.values()):
        raise InvalidArgumentError(1, "save_calibration_file: no block given (accelerometer, "
                                   "gyroscope and magnetometer are all None)")
    g = blocks[TRIAD_GYROSCOPE]
    if g is not None and g.g_sensitivity is not None and blocks[TRIAD_ACCELEROMETER] is None:
        raise InvalidArgumentError(1, "gyroscope.g_sensitivity needs the accelerometer block "
                                   "(it applies to the accelerometer's calibrated output)")
    for triad, b in blocks.items():
        if b is not None and b.g_sensitivity is not None and triad != TRIAD_GYROSCOPE:
            raise InvalidArgumentError(1, "%s.g_sensitivity: only the gyroscope block has a "
                                       "g-sensitivity" % BLOCK_NAMES[triad])
    given = os.fsdecode(os.fspath(path))
    target = os.path.realpath(given)  # a symbolic link: its target is replaced, the link kept
    if os.path.exists(target) and not os.path.isfile(target):
        raise InvalidArgumentError(1, "%s is not a regular file (a directory, device or FIFO): "
                                   "give the name of a calibration file to create or replace"
                                   % given)
    doc: Dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="imucal-blocks-") as tmp:
        for triad, b in blocks.items():
            if b is None:
                continue
            name = BLOCK_NAMES[triad]
            one = os.path.join(tmp, name + ".json")
            b.calibration.save_json(one, triad, float(b.gravity), str(b.method))
            with open(one, encoding="utf-8") as f:
                single = json.load(f)
            if not doc:
                doc = {"format": single["format"], "version": single["version"]}
            block = single[name]
            units = {}
            for key, unit in (("input", b.input_unit), ("output", b.output_unit)):
                if not isinstance(unit, str):
                    raise InvalidArgumentError(1, "%s.%s_unit must be a string, not %s"
                                               % (name, key, type(unit).__name__))
                if unit:
                    units[key] = unit
            if units:
                block["units"] = units
            if b.g_sensitivity is not None:
                K = np.asarray(b.g_sensitivity, dtype=np.float64)
                if K.shape != (3, 3) or not np.all(np.isfinite(K)):
                    raise InvalidArgumentError(1, "gyroscope.g_sensitivity must be a 3x3 array of "
                                               "finite numbers, not %r" % (b.g_sensitivity,))
                block["g_sensitivity"] = [[float(v) for v in row] for row in K]
            doc[name] = block
    text = json.dumps(doc, indent=2, allow_nan=False) + "\n"
    directory = os.path.dirname(os.path.abspath(target))
    try:
        fd, tmp_path = tempfile.mkstemp(prefix="." + os.path.basename(target) + ".", suffix=".tmp",
                                        dir=directory)
    except OSError as e:
        raise IoError(2, "%s: cannot write: %s" % (target, e.strerror or e)) from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        for triad, b in blocks.items():  # the library reads back exactly what was given
            if b is None:
                continue
            back = Calibration.load(tmp_path, triad)
            if not (np.array_equal(back.S, b.calibration.S) and np.array_equal(back.b, b.calibration.b)):
                raise IoError(2, "%s: the %s block did not read back as written" % (target, BLOCK_NAMES[triad]))
        if os.path.exists(target):
            os.chmod(tmp_path, os.stat(target).st_mode & 0o7777)
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp_path, 0o666 & ~umask)
        os.replace(tmp_path, target)
    except OSError as e:
        if os.path.exists(tmp_path):
            os.unlink(tmp_path)
        if isinstance(e, IoError):
            raise
        raise IoError(2, "%s: cannot write: %s" % (target, e.strerror or e)) from None
    except BaseException:
        if os.path.exists(tmp_path):
            os.unlink(tmp_path)
        raise


def load_calibration_file(path: PathLike) -> Dict[str, CalibrationBlock]:
    """Every block of a calibration file, as {"accelerometer": CalibrationBlock, ...} (only the
    blocks the file has). The matrices and biases are parsed and checked by the C library
    (ParseError "file:line:column: ..." for a malformed file, IoError when it cannot be read);
    gravity, method, units and g_sensitivity are taken from the JSON. The reference CSV gives
    its one accelerometer block."""
    out: Dict[str, CalibrationBlock] = {}
    cals = {}
    for triad, name in BLOCK_NAMES.items():
        try:
            cals[name] = Calibration.load(path, triad)
        except OutOfRangeError:
            continue
    meta: Dict[str, Any] = {}
    try:
        with open(os.fspath(path), "rb") as f:
            raw = f.read()
        meta = json.loads(raw.decode("utf-8"))
    except (ValueError, UnicodeDecodeError):
        meta = {}  # the reference CSV: no metadata
    except OSError as e:
        raise IoError(2, "%s: cannot read: %s" % (os.fsdecode(os.fspath(path)), e.strerror or e)) from None
    for name, cal in cals.items():
        m = meta.get(name, {}) if isinstance(meta, dict) else {}
        units = m.get("units", {}) or {}
        K = m.get("g_sensitivity")
        gravity = m.get("gravity", 1.0)
        out[name] = CalibrationBlock(
            calibration=cal, gravity=float(gravity) if math.isfinite(gravity) else 1.0,
            method=m.get("method", ""), input_unit=units.get("input", ""),
            output_unit=units.get("output", ""),
            g_sensitivity=None if K is None else np.array(K, dtype=np.float64))
    return out
