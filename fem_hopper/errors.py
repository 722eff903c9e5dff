"""Errors that the command line turns into a one-line message and exit status 2.

Every failure a user can cause or meet (bad input, no solution, a solve that did not
converge, a result that is not physical) is raised as a :class:`HopperError`
subclass; anything else is a bug and keeps its traceback.
"""

__all__ = [
    "HopperError",
    "InputError",
    "NoSolutionError",
    "ConvergenceError",
    "NotPhysicalError",
]


class HopperError(Exception):
    """Base class of every error that is reported to the user as one line."""


class InputError(HopperError, ValueError):
    """A parameter, scene key or file is invalid; the message names it."""


class NoSolutionError(HopperError):
    """The problem as posed has no solution (e.g. beyond the mass-flow limit)."""


class ConvergenceError(HopperError):
    """A nonlinear solve did not converge."""


class NotPhysicalError(HopperError):
    """A converged solution violates T > 0, L > 0 or the friction sign."""
