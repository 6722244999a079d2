"""Exceptions of motionopt.

Every error the package raises on purpose is a :class:`MotionOptError`. Each
subclass also derives from the builtin that describes it best, so callers may
catch ``ValueError`` or ``RuntimeError`` without knowing this package.
"""

from __future__ import annotations


class MotionOptError(Exception):
    """Base class of all motionopt errors."""


class ProblemFileError(MotionOptError, ValueError):
    """A problem, sweep or data file is malformed or holds a non-physical value.

    The message names the file, the field, the value and what was expected, on one line.
    """

    def __init__(self, file: str, field: str, value: object, expected: str) -> None:
        self.file = str(file)
        self.field = field
        self.value = value
        self.expected = expected
        super().__init__(f"{self.file}: {field} = {value!r}: expected {expected}")


class ParameterError(MotionOptError, ValueError):
    """A function argument is outside its valid range."""


class DataError(MotionOptError, ValueError):
    """A signal or measured data set cannot be evaluated (NaN, gaps, wrong shape)."""


class TrajectoryError(MotionOptError, RuntimeError):
    """A reference trajectory could not be generated (e.g. Ruckig reported an error)."""


class SimulationError(MotionOptError, RuntimeError):
    """The plant simulation failed (integrator error, divergence)."""


class SolverError(MotionOptError, RuntimeError):
    """An optimisation did not converge or is infeasible."""


class ExportError(MotionOptError, RuntimeError):
    """An exported drive profile failed its read-back check."""


class OutputError(MotionOptError, OSError):
    """An output folder or file cannot be written (checked before the work starts)."""
