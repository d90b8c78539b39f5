"""Exceptions of locsolve: one class per kind of failure.

Every error knows where it happened.  ``str(err)`` is one line that editors and ``grep``
understand::

    FILE:LINE:COL: field: what is wrong

``LINE`` and ``COL`` are 1-based and come from the YAML node marks of the offending value;
``field`` is a path into the document such as ``distances[2].squared`` (list indices are
0-based).  Parts that are unknown are left out, e.g. ``FILE: what is wrong``.

The CLI turns any :class:`LocsolveError` into that line on stderr and exit status 2.
"""

from __future__ import annotations


class LocsolveError(Exception):
    """Base class of every error that is the user's to fix (exit status 2)."""

    def __init__(
        self,
        message: str,
        *,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
        field: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.path = path
        self.line = line
        self.column = column
        self.field = field

    def location(self) -> str:
        """``FILE:LINE:COL`` (as much of it as is known)."""
        parts = [self.path if self.path is not None else "<input>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.column is not None:
                parts.append(str(self.column))
        return ":".join(parts)

    def __str__(self) -> str:
        head = self.location()
        if self.field:
            return f"{head}: {self.field}: {self.message}"
        return f"{head}: {self.message}"


class ProblemError(LocsolveError):
    """A problem file cannot be read or breaks a rule of the format (problem-format.md)."""


# --- the file itself -------------------------------------------------------------------


class FileAccessError(ProblemError):
    """The file cannot be read as text: missing, a folder, unreadable, binary, empty."""


class MissingFileError(FileAccessError):
    """No such file."""


class NotAFileError(FileAccessError):
    """A folder, a FIFO, a device... given where a regular file is needed."""


class UnreadableFileError(FileAccessError):
    """The operating system refuses to let us read the file."""


class BinaryFileError(FileAccessError):
    """The file contains NUL bytes or is not UTF-8 text."""


class EmptyFileError(FileAccessError):
    """The file holds no YAML document (empty, blanks or comments only)."""


class YamlSyntaxError(ProblemError):
    """YAML could not parse the file; line and column are YAML's own."""


class NotAMappingError(ProblemError):
    """The YAML document is not a mapping (``key: value`` pairs)."""


class FormatVersionError(ProblemError):
    """``locsolve:`` names a format version this program does not know."""


# --- structure ---------------------------------------------------------------------------


class UnknownKeyError(ProblemError):
    """A key the format does not define."""


class DuplicateKeyError(ProblemError):
    """The same key twice in one mapping."""


class MissingKeyError(ProblemError):
    """A required key is absent."""


class ConflictingKeysError(ProblemError):
    """Two keys that exclude each other (``distances`` list and ``squared_matrix``)."""


class WrongTypeError(ProblemError):
    """A value of the wrong type (e.g. a string where a number is needed)."""


class InvalidValueError(ProblemError):
    """A value of the right type outside its allowed set (dimension 0, unit 'grad', ...)."""


class NonFiniteError(ProblemError):
    """NaN or infinity where a finite number is needed."""


# --- points and pairs --------------------------------------------------------------------


class UnknownPointError(ProblemError):
    """A label that is not in ``points``."""


class RepeatedPointError(ProblemError):
    """The same point twice where distinct points are needed (a pair, a face, ``points``)."""


class DuplicatePairError(ProblemError):
    """A pair listed twice (distances: unordered; directions and bearings: ordered)."""


# --- distances ---------------------------------------------------------------------------


class NegativeDistanceError(ProblemError):
    """A negative distance, squared distance or tolerance."""


class EmptyRangeError(ProblemError):
    """A range whose lower end is above its upper end."""


class ErrorPercentError(ProblemError):
    """A relative ``error`` outside (0%, 100%)."""


class DistanceFormError(ProblemError):
    """Not exactly one of ``squared``, ``range``, ``value``, or a modifier without ``value``."""


class MatrixShapeError(ProblemError):
    """``squared_matrix`` lower/upper is not an n x n list of lists."""


class AsymmetricMatrixError(ProblemError):
    """``squared_matrix`` entry [i][k] differs from [k][i]."""


class DiagonalError(ProblemError):
    """``squared_matrix`` has a non-zero diagonal entry."""


# --- orientations, directions, coordinates ------------------------------------------------


class FaceSizeError(ProblemError):
    """A face with a number of points other than ``dimension``."""


class ApexError(ProblemError):
    """Apexes that are not two distinct points outside the face."""


class SignError(ProblemError):
    """An orientation sign outside {-1, 0, +1} (or same / free / opposite)."""


class DuplicateOrientationError(ProblemError):
    """The same face and apexes listed twice."""


class DirectionFormError(ProblemError):
    """A direction or bearing whose angle fields do not fit the dimension."""


class AngleError(ProblemError):
    """An angle whose range does not fit its kind (unsigned in [0, pi]; signed, 2-D only, in
    [-2 pi, 2 pi] and at most 2 pi wide) or whose form is not one of range / value."""


class CoordinateLengthError(ProblemError):
    """Anchor or truth coordinates whose length is not ``dimension``."""


# --- measurement tables (locsolve convert) -----------------------------------------------


class TableError(LocsolveError):
    """A measurements or anchors table (CSV, TSV) that cannot be converted (not a problem
    file: its own rules, covered by tests/io/test_convert.py)."""


class TableHeaderError(TableError):
    """A header row without the columns a table needs, or with unknown or repeated ones."""


class TableRowError(TableError):
    """A row with another number of cells than the header, or not a table row at all."""


class DisjointRangesError(TableError):
    """A pair measured twice with ranges that do not meet."""


# --- options, outputs, results and the run itself ---------------------------------------


class OptionError(LocsolveError):
    """A solver or command option with a bad value: ``option: what is wrong``.

    The option, not a file, is where the mistake is, so the message has no path slot.  The
    library names the parameter (``tolerance: must be a finite number, got nan``); the command
    line prints :attr:`flag` in its place (``--tolerance: ...``).
    """

    def __init__(self, message: str, *, option: str) -> None:
        super().__init__(message, field=option)
        self.option = option

    @property
    def flag(self) -> str:
        """The command line's spelling of the option: ``noise_distance`` -> ``--noise-distance``
        (an option named as a flag already, ``-o``, stays)."""
        return self.option if self.option.startswith("-") else "--" + self.option.replace("_", "-")

    def cli_line(self) -> str:
        """The error as the command line prints it, naming the flag."""
        return f"{self.flag}: {self.message}"

    def __str__(self) -> str:
        return f"{self.option}: {self.message}"


class OutputError(LocsolveError):
    """An output path that cannot be written (checked before any work): ``PATH: option: what``."""


class ResultFileError(LocsolveError):
    """A file that is not a readable locsolve result."""


class ProblemSizeError(LocsolveError):
    """The problem is larger than locsolve solves without --force."""


class ExecutorError(OptionError):
    """An executor cannot be set up (bad --jobs / --scheduler, dask not installed...)."""


class CompareError(OptionError):
    """``locsolve compare`` cannot run as asked (unknown method, bad trials...)."""


class RegressInputError(LocsolveError):
    """A regression run that cannot start (no problem files, a bad folder...)."""


__all__ = [name for name, value in dict(globals()).items() if isinstance(value, type)]
