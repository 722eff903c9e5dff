"""PETSc options given by the user: parsed by PETSc, errors in one line, unused ones reported.

``fe.petsc_options`` (``--petsc``) is handed to PETSc's own option parser
(``PetscOptionsInsertString`` under a private prefix), so it means exactly what it
would on a PETSc command line.  PETSc errors (an unknown ``-ksp_type``, a
preconditioner the factor package does not provide) become one
:class:`~fem_hopper.errors.InputError` line instead of a PETSc stack, and options that
no PETSc object read (misspelled, or for an object this solver does not have) are
reported as PETSc's ``-options_left`` does.

An option written without its value (``-snes_max_it``, ``-ksp_rtol``) is silently
ignored by PETSc: ``PetscOptionsGetInt``/``GetReal`` treat a missing value as "not
set" and the object keeps its default.  PETSc's option database stores no types; the
only place PETSc states an option's type is its ``-help`` text, printed by the object
that reads it (``-snes_max_it <now 50 : formerly 50>`` for a value, ``-x: <FALSE : ...>``
for a flag, ``-snes_monitor ascii[:...]`` for a viewer; PETSc 3.22 puts a colon after
every name, so a flag is told by its TRUE/FALSE value).  So a valueless option is
checked against the help that a throw-away SNES of the same configuration prints
while it sets up its linear solver on a 1 x 1 matrix (so that the factor package prints
its own options, read only when it factors: ``-mat_mumps_icntl_14``); flags and viewers
(``-snes_monitor``, ``-ksp_converged_reason``, ``-log_view``) pass.
"""

import contextlib
import ctypes
import io
import itertools
import os
import re
import shlex
import sys
import tempfile

from petsc4py import PETSc

from .. import progress
from ..errors import InputError

__all__ = ["parse_petsc_options", "petsc_errors", "report_unused", "unused_options", "snes_reason"]

_PARSE_PREFIX = "fem_hopper_parse_"
_probe_ids = itertools.count()
_reported = set()


def parse_petsc_options(text, defaults=None):
    """``"-snes_monitor -ksp_type gmres"`` -> ``{"snes_monitor": "", "ksp_type": "gmres"}``.

    Args:
        defaults: the solver's own options (``{"ksp_type": "preonly", ...}``) under the
            user's, for the check of options given without a value.

    Raises:
        InputError: unbalanced quotes, a word that is neither an option nor its value
            (PETSc itself would drop it silently), or an option that takes a value
            given without one (PETSc would ignore it silently).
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
    valueless = [name for name, value in parsed.items() if value == ""]
    if valueless:
        # first in this solver's configuration, then in PETSc's default one (gmres, ilu):
        # an option's type belongs to its name, but only the objects that read it print it
        # (a preonly KSP reads no -ksp_rtol)
        needs = _values_needed(dict(defaults or {}, **parsed), valueless)
        rest = [name for name in valueless if name not in needs]
        if rest and defaults:
            needs.update(_values_needed(parsed, rest))
        if needs:
            name, shown = next((n, needs[n]) for n in valueless if n in needs)
            shown = f" (PETSc's help: -{name} <{shown}>)" if shown not in ("", "(null)") else ""
            raise InputError(f"fe.petsc_options = {text!r}: -{name} needs a value{shown}")
    return parsed


def _values_needed(options, names):
    """``{name: help value}`` for the ``names`` that PETSc's help shows as taking a value.

    A SNES on ``COMM_SELF`` (every MPI rank decides alike) with ``options`` under a fresh
    prefix (PETSc prints each prefix's help once per process) runs ``setFromOptions``
    with ``-help``; its help text, written to file descriptor 1, is captured.  A name
    the help does not show (an option of an object this configuration does not create)
    is not judged here; if nothing reads it, :func:`report_unused` names it.
    """
    prefix = f"fem_hopper_probe{next(_probe_ids)}_"
    opts = PETSc.Options()
    for key, value in options.items():
        opts[prefix + key] = value
    had_help = opts.hasName("help")
    opts["help"] = ""
    text = ""
    snes = matrix = None
    sys.stdout.flush()
    saved = os.dup(1)
    # PETSc prints through C stdio to descriptor 1, or (petsc4py, when sys.stdout is
    # not the original one, e.g. under pytest) through Python's sys.stdout: catch both
    python_side = io.StringIO()
    try:
        with tempfile.TemporaryFile() as capture:
            os.dup2(capture.fileno(), 1)
            try:
                with contextlib.redirect_stdout(python_side):
                    snes = PETSc.SNES().create(PETSc.COMM_SELF)
                    snes.setOptionsPrefix(prefix)
                    snes.setFromOptions()
                    # the factor package reads its options (-mat_mumps_icntl_14) only
                    # when it factors: a 1 x 1 matrix makes it print them
                    matrix = PETSc.Mat().createAIJ([1, 1], nnz=1, comm=PETSc.COMM_SELF)
                    matrix.setValue(0, 0, 1.0)
                    matrix.assemble()
                    snes.getKSP().setOperators(matrix)
                    snes.getKSP().setUp()
            except PETSc.Error:
                pass  # a bad type or the like: the real setup names it (petsc_errors)
            finally:
                _flush_c_stdout()
                os.dup2(saved, 1)
            capture.seek(0)
            text = capture.read().decode(errors="replace") + python_side.getvalue()
    finally:
        os.close(saved)
        for obj in (snes, matrix):
            if obj is not None:
                obj.destroy()
        if not had_help:
            opts.delValue("help")
        for key in options:
            opts.delValue(prefix + key)
    needs = {}
    for name in names:
        # "-p_name <now 50 : formerly 50>: ..." or "-p_name <1e-08 : 1e-08>: ..." take a
        # value; flags print "-p_name: <FALSE : FALSE>", viewers "-p_name ascii[...]".
        # Not anchored at a line start: through petsc4py's Python stream some lines
        # arrive joined (the prefix is unique, so "-<prefix><name> <" is unambiguous)
        # PETSc 3.22 writes a colon after every name ("-p_name: <now 50 : formerly 50>",
        # flags "-p_name: <now FALSE : formerly FALSE>"): a flag is told by its value
        match = re.search(rf"-{re.escape(prefix + name)}:? <(?:now )?([^:>]*)", text)
        if match and match.group(1).strip() not in ("TRUE", "FALSE"):
            needs[name] = match.group(1).strip()
    return needs


def _flush_c_stdout():
    """``fflush(NULL)``: PETSc's help is written through C stdio, maybe still buffered."""
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # pragma: no cover - no C library handle
        pass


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
