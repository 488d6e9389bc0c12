"""The exceptions of imucal: one class per status of the C API (imucal_status in imucal.h).

Every failure of the library raises a subclass of ImucalError carrying the status, its name
and the C API's detailed message (file:line:column for a bad file, the argument for a bad
value). IoError is also an OSError, InvalidArgumentError also a ValueError, OutOfRangeError
also an IndexError and OutOfMemoryError also a MemoryError, so code catching the built-in
exceptions keeps working:

    try:
        cal = imucal.Calibration.load("cal.json")
    except OSError as e:          # imucal.IoError: the file could not be read
        ...
    except imucal.ParseError as e:
        print(e.message)          # "cal.json:3:17: ..."
"""
from __future__ import annotations

from typing import Dict, Type

__all__ = [
    "ImucalError", "InvalidArgumentError", "IoError", "ParseError", "DegenerateError",
    "NotConvergedError", "OutOfRangeError", "UnsupportedError", "NullPointerError",
    "StructSizeError", "OutOfMemoryError", "InternalError", "STATUS_NAMES", "error_for_status",
]

#: imucal_status values and their names (IMUCAL_ERR_<name>).
STATUS_NAMES: Dict[int, str] = {
    0: "OK", 1: "INVALID_ARGUMENT", 2: "IO", 3: "PARSE", 4: "DEGENERATE", 5: "NOT_CONVERGED",
    6: "OUT_OF_RANGE", 7: "UNSUPPORTED", 8: "NULL_POINTER", 9: "STRUCT_SIZE", 10: "OUT_OF_MEMORY",
    11: "INTERNAL"}


class ImucalError(RuntimeError):
    """A failure of libimucal. Attributes: `status` (int, imucal_status), `status_name`
    (e.g. "PARSE") and `message` (the C API's message, imucal_last_error_message())."""

    #: The imucal_status of this class (None for the base class).
    STATUS: "int | None" = None

    def __init__(self, status: int, message: str) -> None:
        """An error of `status` with the library's `message`."""
        self.status = status
        self.status_name = STATUS_NAMES.get(status, str(status))
        self.message = message
        RuntimeError.__init__(self, "%s: %s" % (self.status_name, message))

    def __str__(self) -> str:
        """"STATUS_NAME: message"."""
        return "%s: %s" % (self.status_name, self.message)


class InvalidArgumentError(ImucalError, ValueError):
    """IMUCAL_ERR_INVALID_ARGUMENT: an argument is out of its domain (NaN, zero length, ...)."""
    STATUS = 1


class IoError(ImucalError, OSError):
    """IMUCAL_ERR_IO: a file could not be read or written. Also an OSError."""
    STATUS = 2

    def __init__(self, status: int, message: str) -> None:
        """An I/O error with the library's message (OSError's errno and filename stay None)."""
        ImucalError.__init__(self, status, message)


class ParseError(ImucalError):
    """IMUCAL_ERR_PARSE: a file is malformed; the message starts with file:line:column."""
    STATUS = 3


class DegenerateError(ImucalError):
    """IMUCAL_ERR_DEGENERATE: the data do not determine the result."""
    STATUS = 4


class NotConvergedError(ImucalError):
    """IMUCAL_ERR_NOT_CONVERGED: an iterative solver did not converge."""
    STATUS = 5


class OutOfRangeError(ImucalError, IndexError):
    """IMUCAL_ERR_OUT_OF_RANGE: an index or identifier is unknown (e.g. a triad the file
    lacks). Also an IndexError."""
    STATUS = 6


class UnsupportedError(ImucalError):
    """IMUCAL_ERR_UNSUPPORTED: valid but not supported by this version (a newer file)."""
    STATUS = 7


class NullPointerError(ImucalError):
    """IMUCAL_ERR_NULL_POINTER: a required pointer was NULL (a bug of the binding)."""
    STATUS = 8


class StructSizeError(ImucalError):
    """IMUCAL_ERR_STRUCT_SIZE: a struct's size is not accepted (binding and library differ)."""
    STATUS = 9


class OutOfMemoryError(ImucalError, MemoryError):
    """IMUCAL_ERR_OUT_OF_MEMORY: an allocation failed. Also a MemoryError."""
    STATUS = 10


class InternalError(ImucalError):
    """IMUCAL_ERR_INTERNAL: a bug in libimucal; please report the message."""
    STATUS = 11


_BY_STATUS: Dict[int, Type[ImucalError]] = {
    c.STATUS: c for c in (InvalidArgumentError, IoError, ParseError, DegenerateError,
                          NotConvergedError, OutOfRangeError, UnsupportedError, NullPointerError,
                          StructSizeError, OutOfMemoryError, InternalError)}


def error_for_status(status: int, message: str) -> ImucalError:
    """The exception for an imucal_status: its subclass of ImucalError (ImucalError itself for
    a status this version does not know)."""
    return _BY_STATUS.get(status, ImucalError)(status, message)
