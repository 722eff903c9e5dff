"""PETSc options given by the user: parsed by PETSc, errors in one line, unused ones reported.

``fe.petsc_options`` (``--petsc``) is handed to PETSc's own option parser
(``PetscOptionsInsertString`` under a private prefix), so it means exactly what it
would on a PETSc command line.  PETSc errors (an unknown ``-ksp_type``, a
preconditioner the factor package does not provide) become one
:class:`~fem_hopper.errors.InputError` line instead of a PETSc stack, and options that
no PETSc object read (misspelled, or for an object this solver does not have) are
reported as PETSc's ``-options_left`` does.
"""

import contextlib
import ctypes
import shlex

from petsc4py import PETSc

from .. import progress
from ..errors import InputError

__all__ = ["parse_petsc_options", "petsc_errors", "report_unused", "unused_options", "snes_reason"]

_PARSE_PREFIX = "fem_hopper_parse_"
_reported = set()


def parse_petsc_options(text):
    """``"-snes_monitor -ksp_type gmres"`` -> ``{"snes_monitor": "", "ksp_type": "gmres"}``.

    Raises:
        InputError: unbalanced quotes, or a word that is neither an option nor its value
            (PETSc itself would drop it silently).
    """
    if not text or not text.strip():
        return {}
    try:
        words = shlex.split(text)
    except ValueError as exc:
        raise InputError(f"fe.petsc_options = {text!r}: {exc}") from None
    opts = PETSc.Options()
    opts.prefixPush(_PARSE_PREFIX)
    try:
        opts.insertString(text)
    except PETSc.Error as exc:
        raise InputError(f"fe.petsc_options = {text!r}: {petsc_message(exc)}") from None
    finally:
        opts.prefixPop()
    parsed = {}
    for key, value in opts.getAll().items():
        if key.startswith(_PARSE_PREFIX):
            parsed[key[len(_PARSE_PREFIX):]] = "" if value is None else str(value)
            opts.delValue(key)
    if not parsed:
        raise InputError(f"fe.petsc_options = {text!r}: no option (PETSc options start with '-')")
    values = set(parsed.values())
    for word in words:
        if not word.startswith("-") and word not in values:
            raise InputError(f"fe.petsc_options = {text!r}: value {word!r} without an option")
    return parsed


def petsc_message(exc):
    """The last, most specific line of a PETSc error (without the stack)."""
    lines = [line.split("]", 1)[-1].strip() for line in str(exc).splitlines() if line.strip()]
    return lines[-1] if lines else f"PETSc error {getattr(exc, 'ierr', '?')}"


@contextlib.contextmanager
def petsc_errors(options_text):
    """Turn a PETSc error inside the block into an InputError naming the options."""
    try:
        yield
    except PETSc.Error as exc:
        given = f" (fe.petsc_options = {options_text!r})" if options_text else ""
        message = petsc_message(exc)
        if "MatSolverType" in message:
            message += " (-pc_factor_mat_solver_type petsc selects PETSc's own factorisations)"
        raise InputError(f"fe: PETSc refused the solver setup{given}: {message}") from None


def _used_query():
    """``PetscOptionsUsed`` from the loaded PETSc library (not wrapped by petsc4py)."""
    try:
        lib = ctypes.CDLL(PETSc.__file__)
        query = lib.PetscOptionsUsed
    except (OSError, AttributeError):  # pragma: no cover - a PETSc build without the symbol
        return None
    query.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_int)]
    query.restype = ctypes.c_int
    return query


def unused_options(prefix, names):
    """The ``names`` (without ``prefix``) that no PETSc object has read; ``[]`` if unknown."""
    query = _used_query()
    if query is None:
        return []
    unused = []
    for name in names:
        used = ctypes.c_int(0)
        if query(None, (prefix + name).encode(), ctypes.byref(used)) == 0 and not used.value:
            unused.append(name)
    return unused


def report_unused(prefix, names):
    """Warn once per option that PETSc did not use (typically a misspelling)."""
    fresh = [n for n in unused_options(prefix, names) if n not in _reported]
    if fresh:
        _reported.update(fresh)
        progress.warn("PETSc option(s) " + ", ".join("-" + n for n in fresh) + " were not used "
                      "by any solver object (misspelled, or not applicable to fe.linear_solver)")


_SNES_REASONS = {
    -1: "function domain error", -2: "function count exceeded", -3: "linear solve failed",
    -4: "residual became NaN", -5: "maximum iterations reached", -6: "line search failed",
    -7: "inner solve failed", -8: "local minimum (Jacobian singular?)", -9: "trust region collapsed",
    -10: "Jacobian domain error", -11: "diverged",
}


def snes_reason(reason):
    """``SNES reason -5 (maximum iterations reached)``: a converged reason in words."""
    return f"SNES reason {reason} ({_SNES_REASONS.get(reason, 'diverged')})"
