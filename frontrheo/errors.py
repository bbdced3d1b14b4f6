"""Exception hierarchy.

Every error a user can cause derives from :class:`FrontrheoError`; the command-line
interface prints such errors as one line (``error: ...``) and exits non-zero. Like pint,
the concrete classes also subclass a builtin so callers can catch either.
"""


class FrontrheoError(Exception):
    """Base class of all errors raised for bad input or failed analyses."""


class UnitError(FrontrheoError, ValueError):
    """A quantity has a missing or wrong unit, or cannot be parsed."""


class SetupError(FrontrheoError, ValueError):
    """The experimental setup is impossible or inconsistent (negative height, ...)."""


class VideoError(FrontrheoError, OSError):
    """A recording is missing, empty, unreadable or not a video."""


class TrackingError(FrontrheoError, RuntimeError):
    """No usable front was found in a recording."""


class RunFileError(FrontrheoError, ValueError):
    """A run.h5 trace file breaks the simulator-toolkit contract."""
