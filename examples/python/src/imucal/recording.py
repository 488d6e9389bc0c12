"""Reading CSV recordings into numpy arrays: imucal.read_csv().

The C API has no recording reader (imucal.h reads calibrations, not recordings), so this is a
Python reader following the rules of libimucal's C++ reader (imucal/recording_io.hpp): a header
row, comma, semicolon, tab or whitespace delimiters (picked from the first line), CRLF or CR
line ends, a UTF-8 byte order mark, `#` comment lines and blank lines; columns recognised by
name with the same normalisation and aliases (t, time, timestamp, millis, micros, nanos,
ax/acc_x/accel_x/a_x, gx/gyr_x/gyro_x, mx/mag_x, temp, ...; a unit in parentheses or brackets
or as a suffix such as `_g`, `_dps`, `_ms` is removed; a time unit is applied); unknown
columns ignored. Every rejection raises imucal.ParseError whose message starts with
`file:line:column:`; a file that cannot be read raises imucal.IoError (an OSError).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._core import RecordingView
from .errors import InvalidArgumentError, IoError, ParseError

__all__ = ["Recording", "read_csv", "canonical_column"]

F64 = npt.NDArray[np.float64]

_TIME_UNITS = {"s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "\u00b5s": 1e-6, "\u03bcs": 1e-6,
               "ns": 1e-9}
_ACC = ("a", "acc", "accel", "accl", "acceleration", "accelerometer")
_GYR = ("g", "gyr", "gyro", "gyroscope", "gyrometer")
_MAG = ("m", "mag", "magn", "magnetometer", "magnetic")
_UNIT_SUFFIXES = ("_m/s^2", "_m/s2", "_rad/s", "_deg/s", "_mps2", "_degc", "_rads", "_degs",
                  "_ms2", "_sec", "_dps", "_rps", "_ut", "_ms", "_us", "_ns", "_g", "_c", "_s",
                  "_gauss")
_GROUPS = {"accel": ("ax", "ay", "az"), "gyro": ("gx", "gy", "gz"), "mag": ("mx", "my", "mz")}


def _alias(n: str) -> str:
    """The canonical name of a normalised name, "" when unknown."""
    if n in ("t", "time", "timestamp", "t_s", "time_s", "timestamp_s", "millis", "micros",
             "nanos"):
        return "t"
    if n in ("temp", "temperature", "temp_c", "t_c", "tmp", "temperature_c", "die_temp"):
        return "temp"
    if len(n) < 2 or n[-1] not in "xyz":
        return ""
    prefix = n[:-1]
    if prefix.endswith("_"):
        prefix = prefix[:-1]
    for letter, names in (("a", _ACC), ("g", _GYR), ("m", _MAG)):
        if prefix in names:
            return letter + n[-1]
    return ""


def canonical_column(name: str) -> Tuple[str, float]:
    """The canonical name (t, ax, ay, az, gx, gy, gz, mx, my, mz, temp; "" when unknown) a
    header name maps to, and the time factor its unit implies (1.0 unless it is a time column
    in ms, us or ns)."""
    n = name.strip().strip('"').strip().lower()
    scale = 0.0
    if n and n[-1] in ")]":
        p = n.rfind("(" if n[-1] == ")" else "[")
        if p >= 0:
            scale = _TIME_UNITS.get(n[p + 1:-1].strip(), 0.0)
            n = n[:p].strip()
    m = ""
    for c in n:
        if c in " \t-.":
            if m and not m.endswith("_"):
                m += "_"
        else:
            m += c
    m = m.rstrip("_")
    canonical = _alias(m)
    if scale == 0.0:
        scale = {"millis": 1e-3, "micros": 1e-6, "nanos": 1e-9}.get(m, 0.0)
    if not canonical:
        best = ""
        for suf in _UNIT_SUFFIXES:
            if m.endswith(suf) and len(suf) > len(best) and len(m) > len(suf):
                best = suf
        if best:
            canonical = _alias(m[:-len(best)])
            if canonical == "t" and scale == 0.0:
                scale = _TIME_UNITS.get(best[1:], 0.0)
    return canonical, (scale if canonical == "t" and scale != 0.0 else 1.0)


@dataclass
class Recording:
    """A recording read from a file: t_s (n,) seconds; accel, gyro, mag (n, 3) or None when
    the file lacks them; temp (n,) or None; in the file's units. `columns` maps each field of
    a row to its canonical name ("" for an ignored column); `warnings` lists what the reader
    accepted but a person should know (a truncated last line that was dropped, ...)."""

    path: str
    t_s: F64
    accel: Optional[F64] = None
    gyro: Optional[F64] = None
    mag: Optional[F64] = None
    temp: Optional[F64] = None
    columns: List[Tuple[str, str]] = field(default_factory=list)
    warnings: List[str] = field(default_factory=list)

    def __len__(self) -> int:
        """The number of samples."""
        return int(self.t_s.shape[0])

    def view(self) -> RecordingView:
        """The recording as an imucal.RecordingView for the calibration methods (which need
        the accelerometer: ValueError when the file has none)."""
        if self.accel is None:
            raise InvalidArgumentError(1, "%s has no accelerometer columns (ax, ay, az); the calibration "
                             "methods need them" % self.path)
        return RecordingView(self.t_s, self.accel, self.gyro, self.mag)


def _split(line: str, delim: str) -> List[str]:
    return line.split() if delim == " " else line.split(delim)


def _field_column(line: str, delim: str, index: int) -> int:
    """1-based column of field `index` of a line."""
    if delim == " ":
        pos, k = 0, -1
        while pos < len(line):
            while pos < len(line) and line[pos] in " \t":
                pos += 1
            k += 1
            if k == index:
                return pos + 1
            while pos < len(line) and line[pos] not in " \t":
                pos += 1
        return len(line) + 1
    pos = 0
    for _ in range(index):
        pos = line.index(delim, pos) + 1
    return pos + 1


def _show(text: str) -> str:
    text = text if len(text) <= 40 else text[:40] + "..."
    return "".join(c if c.isprintable() else "\\x%02x" % (ord(c) & 0xFF) for c in text)


def _number(text: str) -> Optional[float]:
    t = text.strip()
    if len(t) >= 2 and t[0] == '"' and t[-1] == '"':
        t = t[1:-1].strip()
    try:
        v = float(t)
    except ValueError:
        return None
    return v


def read_csv(path: Union[str, "os.PathLike[str]"], *, columns: Optional[Sequence[str]] = None,
             skip_lines: int = 0, sample_rate_hz: Optional[float] = None,
             time_scale: Optional[float] = None, delimiter: Optional[str] = None,
             allow_no_time: bool = False) -> Recording:
    """Reads a CSV recording (see the module's documentation for the accepted layouts).

    columns: names for a headerless file, one per field ("-" skips a field); a first line that
    does not parse as numbers is then skipped as a header. skip_lines: lines dropped unread
    first. sample_rate_hz: the timestamps i / rate when the file has no time column.
    time_scale: a factor for the time column (overrides the unit its name implies).
    delimiter: ",", ";", "\\t" or " " (runs of blanks); None picks it from the first line.
    allow_no_time: without time column or rate, the timestamps are the sample indices.

    Raises ParseError "file:line:column: reason" for a malformed file, IoError for a file that
    cannot be read, InvalidArgumentError for bad arguments."""
    name = os.fspath(path)
    if sample_rate_hz is not None and not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise InvalidArgumentError(1, "sample_rate_hz must be finite and positive, not %r"
                                   % (sample_rate_hz,))
    if time_scale is not None and not (math.isfinite(time_scale) and time_scale > 0):
        raise InvalidArgumentError(1, "time_scale must be finite and positive, not %r" % (time_scale,))
    if delimiter is not None and delimiter not in (",", ";", "\t", " "):
        raise InvalidArgumentError(1, "delimiter must be ',', ';', '\\t' or ' ', not %r" % (delimiter,))
    if skip_lines < 0:
        raise InvalidArgumentError(1, "skip_lines must be >= 0, not %d" % skip_lines)
    try:
        with open(name, "rb") as f:
            data = f.read()
    except OSError as e:
        raise IoError(2, "%s: cannot read: %s" % (name, e.strerror or e)) from None
    text = data.decode("utf-8", errors="replace")
    if text.startswith("\ufeff"):
        text = text[1:]
    ends_with_newline = text.endswith(("\n", "\r"))
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if ends_with_newline:
        lines.pop()

    def fail(line_no: int, col: int, why: str) -> ParseError:
        return ParseError(3, "%s:%d:%d: %s" % (name, line_no, col, why))

    rows = [(i + 1, ln) for i, ln in enumerate(lines) if i >= skip_lines]
    rows = [(n, ln) for n, ln in rows if ln.strip() and not ln.lstrip().startswith("#")]
    if not rows:
        raise fail(max(len(lines), 1), 1, "no data: the file has no header and no data rows")
    first_no, first = rows[0]
    delim = delimiter or ("," if "," in first else ";" if ";" in first else "\t" if "\t" in first
                          else " ")
    first_fields = _split(first, delim)
    header_no = 0
    if columns is not None:
        names = [str(c) for c in columns]
        if any(n != "-" and _number(v) is None for n, v in zip(names, first_fields)):
            header_no = first_no
            rows = rows[1:]
    elif any(_number(v) is None for v in first_fields):
        names = [v.strip().strip('"') for v in first_fields]
        header_no = first_no
        rows = rows[1:]
    else:
        raise fail(first_no, 1, "no header row (a first line naming the columns, e.g. "
                   "t,ax,ay,az): add one or pass columns=[...]")
    mapping: List[Tuple[str, str]] = []
    t_factor = 1.0
    for k, n in enumerate(names):
        if n == "-":
            mapping.append((n, ""))
            continue
        canon, scale = canonical_column(n)
        if columns is not None and not canon:
            raise InvalidArgumentError(1, "columns[%d]: unknown column name %r (known: t, ax, ay, "
                                       "az, gx, gy, gz, mx, my, mz, temp, or - to skip)" % (k, n))
        if canon and canon in [c for _, c in mapping]:
            where = "columns[%d]" % k if columns is not None else "%s:%d:%d" % (
                name, header_no, _field_column(first, delim, k))
            raise (InvalidArgumentError(1, "%s: column %r is a second %s" % (where, n, canon))
                   if columns is not None else
                   fail(header_no, _field_column(first, delim, k),
                        "column %r is a second %s column" % (_show(n), canon)))
        if canon == "t":
            t_factor = scale
        mapping.append((n, canon))
    canon_index = {c: k for k, (_, c) in enumerate(mapping) if c}
    err_line = header_no or first_no
    present = {}
    for g, axes in _GROUPS.items():
        have = [a for a in axes if a in canon_index]
        if have and len(have) != 3:
            missing = [a for a in axes if a not in canon_index]
            raise fail(err_line, 1, "the %s columns are incomplete: %s found, %s missing"
                       % (g, ", ".join(have), ", ".join(missing)))
        present[g] = bool(have)
    if not any(present.values()):
        raise fail(err_line, 1, "no sensor columns: expected ax, ay, az and/or gx, gy, gz and/or "
                   "mx, my, mz (or names such as acc_x, gyro_x, mag_x); found %s"
                   % ", ".join(repr(_show(n)) for n, _ in mapping))
    has_time = "t" in canon_index
    if not has_time and sample_rate_hz is None and not allow_no_time:
        raise fail(err_line, 1, "no time column (t, time, timestamp, millis, ...): add one or "
                   "pass sample_rate_hz=")
    if time_scale is not None:
        t_factor = time_scale
    used = sorted(canon_index.items(), key=lambda kv: kv[1])
    values = {c: [] for c, _ in used}
    warnings: List[str] = []
    for r, (line_no, line) in enumerate(rows):
        fields = _split(line, delim)
        last = r == len(rows) - 1 and not ends_with_newline
        if len(fields) != len(mapping):
            if last and len(fields) < len(mapping):
                warnings.append("%s:%d: the last line has %d of %d fields and no line end (cut "
                                "off mid-write?): dropped" % (name, line_no, len(fields), len(mapping)))
                break
            raise fail(line_no, 1, "expected %d fields as in the header, found %d"
                       % (len(mapping), len(fields)))
        row = {}
        bad = None
        for c, k in used:
            v = _number(fields[k])
            if v is None or not math.isfinite(v):
                bad = (k, "%s: %r is not a %snumber" % (
                    c, _show(fields[k].strip()), "finite " if v is not None else ""))
                break
            row[c] = v
        if bad is not None:
            if last:
                warnings.append("%s:%d: the last line does not parse and has no line end (cut "
                                "off mid-write?): dropped" % (name, line_no))
                break
            raise fail(line_no, _field_column(line, delim, bad[0]), bad[1])
        for c, v in row.items():
            values[c].append(v)
        if has_time and len(values["t"]) > 1 and not values["t"][-1] > values["t"][-2]:
            raise fail(line_no, _field_column(line, delim, canon_index["t"]),
                       "time %s does not increase (previous %s)"
                       % (_show(fields[canon_index["t"]].strip()), repr(values["t"][-2])))
    n = len(values[used[0][0]])
    if n == 0:
        raise fail(err_line, 1, "no data rows after the header")
    if has_time:
        t = np.array(values["t"], dtype=np.float64) * t_factor
    elif sample_rate_hz is not None:
        t = np.arange(n, dtype=np.float64) / float(sample_rate_hz)
    else:
        t = np.arange(n, dtype=np.float64)

    def group(g: str) -> Optional[F64]:
        if not present[g]:
            return None
        return np.ascontiguousarray(np.column_stack([values[a] for a in _GROUPS[g]]),
                                    dtype=np.float64)

    temp = np.array(values["temp"], dtype=np.float64) if "temp" in values else None
    return Recording(path=name, t_s=t, accel=group("accel"), gyro=group("gyro"), mag=group("mag"),
                     temp=temp, columns=mapping, warnings=warnings)
