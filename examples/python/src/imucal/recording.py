"""Reading CSV recordings into numpy arrays: imucal.read_csv().

The C API has no recording reader (imucal.h reads calibrations, not recordings), so this is a
Python reader following the rules of libimucal's C++ reader (imucal/recording_io.hpp): a header
row, comma, semicolon, tab or whitespace delimiters (picked from the first line), CRLF or CR
line ends, a UTF-8 byte order mark, `#` comment lines and blank lines; columns recognised by
name with the same normalisation and aliases (t, time, timestamp, millis, micros, nanos,
ax/acc_x/accel_x/a_x, gx/gyr_x/gyro_x, mx/mag_x, temp, ...; a unit in parentheses or brackets
or as a suffix such as `_g`, `_dps`, `_ms` is removed; a time unit is applied); the ROS
`rostopic echo -p` and PlotJuggler names of sensor_msgs/Imu (field.linear_acceleration.x,
/imu/angular_velocity/x; SI units, in Recording.units) with `%time` and field.header.stamp in
ns (the stamp is the time column when both are there) and a bare time column of epoch
nanoseconds; the MPU-6050 sketch's AcX ... GyZ, Tmp; unknown columns ignored. A boot banner
before the table is skipped with a warning naming skip_lines; a last line without line end
that is short of fields or does not parse (a logger killed mid-write) is dropped with a
warning. Every rejection raises imucal.ParseError whose message starts with
`file:line:column:`; a file that cannot be read raises imucal.IoError (an OSError).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._core import RecordingView
from .errors import InvalidArgumentError, IoError, ParseError

__all__ = ["Recording", "read_csv", "canonical_column", "column_unit"]

F64 = npt.NDArray[np.float64]

_TIME_UNITS = {"s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "\u00b5s": 1e-6, "\u03bcs": 1e-6,
               "ns": 1e-9}
# "ac" and "gy": the classic MPU-6050 sketch's AcX, AcY, AcZ, GyX, GyY, GyZ.
_ACC = ("a", "ac", "acc", "accel", "accl", "acceleration", "accelerometer")
_GYR = ("g", "gy", "gyr", "gyro", "gyroscope", "gyrometer")
_MAG = ("m", "mag", "magn", "magnetometer", "magnetic")
_UNIT_SUFFIXES = ("_m/s^2", "_m/s2", "_rad/s", "_deg/s", "_mps2", "_degc", "_rads", "_degs",
                  "_ms2", "_sec", "_dps", "_rps", "_ut", "_ms", "_us", "_ns", "_g", "_c", "_s",
                  "_gauss")
_GROUPS = {"accel": ("ax", "ay", "az"), "gyro": ("gx", "gy", "gz"), "mag": ("mx", "my", "mz")}
# The ROS sensor_msgs fields (`rostopic echo -p`: field.linear_acceleration.x; PlotJuggler:
# /imu/linear_acceleration/x, any topic before it), in SI units as sensor_msgs states them.
_ROS_FIELDS = (("linear_acceleration_", "a", "m/s^2"), ("angular_velocity_", "g", "rad/s"),
               ("magnetic_field_", "m", "T"))
# A first timestamp of a bare time column ("t", "time", PlotJuggler's "__time") this large is
# nanoseconds since 1970 (1e17 ns is 1973; 1e17 s would be 3e9 years).
_EPOCH_NS = 1e17
_SENSOR_NAMES = ("ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz")


def _ros_field(n: str) -> Optional[Tuple[str, str]]:
    """(canonical name, SI unit) of a normalised ROS field name, None when it is none."""
    if len(n) < 3 or n[-1] not in "xyz":
        return None
    stem = n[:-1]
    for suffix, letter, unit in _ROS_FIELDS:
        if stem.endswith(suffix) and (len(stem) == len(suffix) or stem[-len(suffix) - 1] == "_"):
            return letter + n[-1], unit
    return None


def _ros_time_ns(n: str) -> bool:
    """rostopic's %time (when the message was received) and field.header.stamp (the sensor's
    stamp): nanoseconds."""
    return n in ("%time", "field_header_stamp", "header_stamp") or (
        len(n) > 13 and n.endswith("_header_stamp"))


def _alias(n: str) -> str:
    """The canonical name of a normalised name, "" when unknown."""
    if n in ("t", "time", "timestamp", "t_s", "time_s", "timestamp_s", "millis", "micros",
             "nanos") or _ros_time_ns(n):
        return "t"
    ros = _ros_field(n)
    if ros:
        return ros[0]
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


def _sensor_unit(unit: str) -> str:
    """The unit a sensor column's name states, spelt as Recording.units has it; "" when
    none is known."""
    unit = unit[1:] if unit.startswith("_") else unit
    if unit in ("m/s^2", "m/s2", "mps2", "ms2", "m_s^2", "m_s2"):
        return "m/s^2"
    if unit == "g":
        return "g"
    if unit in ("deg/s", "dps", "degs", "deg_s", "\u00b0/s"):
        return "deg/s"
    if unit in ("rad/s", "rads", "rps", "rad_s"):
        return "rad/s"
    if unit in ("ut", "\u00b5t", "\u03bct"):
        return "uT"
    if unit == "gauss":
        return "gauss"
    if unit in ("t", "tesla"):
        return "T"
    return ""


def _parse_column(name: str) -> Tuple[str, float, str]:
    """(canonical name, time factor its name states or 0.0 when none, sensor unit or "") of a
    header name, by the rules of the C++ reader (parse_column_name in recording_io.cpp)."""
    s = name.strip()
    if len(s) >= 2 and s[0] == '"' and s[-1] == '"':
        s = s[1:-1].strip()
    n = "".join(chr(ord(c) + 32) if "A" <= c <= "Z" else c for c in s)  # ASCII only, as C++
    scale, bracket_unit = 0.0, ""
    if n and n[-1] in ")]":
        p = n.rfind("(" if n[-1] == ")" else "[")
        if p >= 0:
            bracket_unit = n[p + 1:-1].strip()
            scale = _TIME_UNITS.get(bracket_unit, 0.0)
            n = n[:p].strip()
    # Blanks, '-', '.' and '/' inside a name become single underscores (field.linear_
    # acceleration.x, /imu/angular_velocity/x, PlotJuggler's __time); leading ones go.
    slashes = "/" in n and "m/s" not in n and "rad/s" not in n and "deg/s" not in n
    m = ""
    for c in n:
        if c in " \t-." or (slashes and c == "/") or (c == "_" and not m):
            if m and not m.endswith("_"):
                m += "_"
        else:
            m += c
    m = m.rstrip("_")
    canonical, unit = _alias(m), ""
    if scale == 0.0:
        scale = {"millis": 1e-3, "micros": 1e-6, "nanos": 1e-9}.get(m, 0.0)
        if scale == 0.0 and _ros_time_ns(m):
            scale = 1e-9
    if not canonical:
        best = ""
        for suf in _UNIT_SUFFIXES:
            if m.endswith(suf) and len(suf) > len(best) and len(m) > len(suf):
                best = suf
        if best:
            canonical = _alias(m[:-len(best)])
            if canonical == "t" and scale == 0.0:
                scale = _TIME_UNITS.get(best[1:], 0.0)
            if canonical not in ("", "t", "temp"):
                unit = _sensor_unit(best)
    else:
        ros = _ros_field(m)
        if ros:
            unit = ros[1]
    if bracket_unit and canonical not in ("", "t", "temp"):
        unit = _sensor_unit(bracket_unit)
    return canonical, (scale if canonical == "t" else 0.0), unit


def canonical_column(name: str) -> Tuple[str, float]:
    """The canonical name (t, ax, ay, az, gx, gy, gz, mx, my, mz, temp; "" when unknown) a
    header name maps to, and the time factor its unit implies (1.0 unless it is a time column
    in ms, us or ns: "t_ms", "Time (us)", "millis", ROS's "%time" and "field.header.stamp")."""
    canonical, scale, _ = _parse_column(name)
    return canonical, (scale if scale != 0.0 else 1.0)


def column_unit(name: str) -> str:
    """The unit a sensor column's header name states ("m/s^2", "g", "rad/s", "deg/s", "T",
    "uT", "gauss"), "" when it states none: "acc_x_mps2" and "gx (deg/s)" say it, the ROS and
    PlotJuggler names of sensor_msgs/Imu (field.linear_acceleration.x,
    /imu/angular_velocity/x) are SI (m/s^2, rad/s, T)."""
    return _parse_column(name)[2]


@dataclass
class Recording:
    """A recording read from a file: t_s (n,) seconds; accel, gyro, mag (n, 3) or None when
    the file lacks them; temp (n,) or None; in the file's units. `columns` maps each field of
    a row to its canonical name ("" for an ignored column); `units` the unit the column names
    state per group ("accel": "m/s^2" for ROS names, ...; a group is absent when its names
    state none or disagree); `warnings` lists what the reader accepted but a person should know
    (a boot banner skipped, a truncated last line that was dropped, ...)."""

    path: str
    t_s: F64
    accel: Optional[F64] = None
    gyro: Optional[F64] = None
    mag: Optional[F64] = None
    temp: Optional[F64] = None
    columns: List[Tuple[str, str]] = field(default_factory=list)
    warnings: List[str] = field(default_factory=list)
    units: Dict[str, str] = field(default_factory=dict)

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

    def pick_delimiter(line: str) -> str:
        return delimiter or ("," if "," in line else ";" if ";" in line else "\t" if "\t" in line
                             else " ")

    def used_fields(fields: List[str]) -> List[str]:
        if columns is None:
            return fields
        return [v for k, v in enumerate(fields) if k >= len(columns) or str(columns[k]) != "-"]

    def names_sensor(fields: List[str]) -> bool:
        return any(_parse_column(v)[0] in _SENSOR_NAMES for v in fields)

    def data_row(fields: List[str]) -> bool:
        return len(fields) == len(columns) and all(_number(v) is not None
                                                  for v in used_fields(fields))

    first_no, first = rows[0]
    delim = pick_delimiter(first)
    first_fields = _split(first, delim)
    is_header = any(v.strip() and _number(v) is None for v in used_fields(first_fields))
    warnings: List[str] = []
    hint = ""
    # A boot banner before the table ("MPU6050 connection successful", "Initializing I2C
    # devices..."): a first line naming no sensor column (or, with columns, not a data row of
    # them). The next 32 lines are searched for the header (a line naming a sensor column)
    # or, with columns, the first data row; found, the lines before it are skipped with a
    # warning naming skip_lines. Not found, the error hints the skip_lines of a line that
    # looks like the start of a table. As the C++ reader (csv_stream.cpp).
    banner_header_no = 0
    if is_header and (len(first_fields) != len(columns) if columns is not None
                      else not names_sensor(first_fields)):
        table_line, text_lines, last_text, found = 0, 1, first_no, None
        for j, (n2, line2) in enumerate(rows[1:33], 1):
            d2 = pick_delimiter(line2)
            f2 = _split(line2, d2)
            if table_line == 0 and d2 != " " and len(f2) >= 2:
                table_line = n2
            if data_row(f2) if columns is not None else names_sensor(f2):
                found = (j, n2, line2, d2)
                break
            text_lines += 1
            last_text = n2
        if found is not None:
            j, n2, line2, d2 = found
            if columns is None or text_lines > 1:
                warnings.append(
                    "%s:%d: the %s is on line %d; the %d lines before it (from line %d, %r: a "
                    "boot banner?) were skipped (skip_lines=%d says so)"
                    % (name, n2, "first data row" if columns is not None else "header", n2,
                       n2 - 1 - first_no + 1, first_no, _show(first), n2 - 1))
            rows = rows[j:]
            first_no, first, delim = n2, line2, d2
            first_fields = _split(first, delim)
            is_header = columns is None
            banner_header_no = last_text if columns is not None else 0
        else:
            if table_line > first_no:
                hint = (" (line %d, %r, looks like a boot banner; if the table starts on line %d, "
                        "pass skip_lines=%d)" % (first_no, _show(first), table_line,
                                                 table_line - 1))
            if columns is not None:
                raise fail(first_no, 1, "line %d has %d fields, columns names %d, and no data row "
                           "follows in the next 32 lines%s"
                           % (first_no, len(first_fields), len(columns), hint))
    header_no = 0
    if columns is not None:
        names = [str(c) for c in columns]
        if is_header:
            header_no = first_no
            rows = rows[1:]
        elif banner_header_no:
            header_no = banner_header_no
    elif is_header:
        names = [v.strip().strip('"') for v in first_fields]
        header_no = first_no
        rows = rows[1:]
    else:
        raise fail(first_no, 1, "no header row (a first line naming the columns, e.g. "
                   "t,ax,ay,az): add one or pass columns=[...]")

    def layout_fail(line_no: int, col: int, why: str) -> ParseError:
        return fail(line_no, col, why + hint)

    parsed = [_parse_column(n) if n != "-" else ("", 0.0, "") for n in names]
    if columns is not None:
        for k, n in enumerate(names):
            if n != "-" and not parsed[k][0]:
                raise InvalidArgumentError(1, "columns[%d]: unknown column name %r (known: t, ax, "
                                           "ay, az, gx, gy, gz, mx, my, mz, temp, or - to skip)"
                                           % (k, n))
    # rostopic echo -p writes both %time (when the message was received) and
    # field.header.stamp (the sensor's stamp): the stamp is the time column.
    if sum(1 for c, _, _ in parsed if c == "t") == 2:
        parsed = [("", 0.0, "") if c == "t" and names[k].strip().strip('"').strip() == "%time"
                  else (c, sc, u) for k, (c, sc, u) in enumerate(parsed)]
    mapping: List[Tuple[str, str]] = []
    t_factor, t_named_unit = 1.0, False
    for k, n in enumerate(names):
        canon, scale, _ = parsed[k]
        if canon and canon in [c for _, c in mapping]:
            if columns is not None:
                raise InvalidArgumentError(1, "columns[%d]: column %r is a second %s"
                                           % (k, n, canon))
            raise layout_fail(header_no, _field_column(first, delim, k),
                              "column %r is a second %s column" % (_show(n), canon))
        if canon == "t":
            t_factor, t_named_unit = (scale, True) if scale != 0.0 else (1.0, False)
        mapping.append((n, canon))
    canon_index = {c: k for k, (_, c) in enumerate(mapping) if c}
    err_line = header_no or first_no
    present = {}
    units: Dict[str, str] = {}
    for g, axes in _GROUPS.items():
        have = [a for a in axes if a in canon_index]
        if have and len(have) != 3:
            missing = [a for a in axes if a not in canon_index]
            raise layout_fail(err_line, 1, "the %s columns are incomplete: %s found, %s missing"
                              % (g, ", ".join(have), ", ".join(missing)))
        present[g] = bool(have)
        if have:
            stated = {parsed[canon_index[a]][2] for a in axes}
            if len(stated) == 1 and "" not in stated:
                units[g] = stated.pop()
    if not any(present.values()):
        raise layout_fail(err_line, 1, "no sensor columns: expected ax, ay, az and/or gx, gy, gz "
                          "and/or mx, my, mz (or names such as acc_x, gyro_x, mag_x); found %s"
                          % ", ".join(repr(_show(n)) for n, _ in mapping))
    has_time = "t" in canon_index
    if not has_time and sample_rate_hz is None and not allow_no_time:
        raise layout_fail(err_line, 1, "no time column (t, time, timestamp, millis, ...): add one or "
                   "pass sample_rate_hz=")
    if time_scale is not None:
        t_factor = time_scale
    used = sorted(canon_index.items(), key=lambda kv: kv[1])
    values = {c: [] for c, _ in used}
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
        # A bare time name ("t", "time", "__time"): the first timestamp decides (ns epoch stamps).
        if time_scale is None and not t_named_unit and abs(values["t"][0]) >= _EPOCH_NS:
            t_factor = 1e-9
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
                     temp=temp, columns=mapping, warnings=warnings, units=units)
