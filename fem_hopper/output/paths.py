"""Files and folders a command writes, checked before it computes.

A bad path found only when the results are written costs the whole solve (or was a
traceback), and a file of an earlier run left where a failed run would have written
looks like its result: every command checks its output paths first and removes its
own older files (rank 0 only under MPI).
"""

import json
import os
import sys
import tempfile

from ..errors import InputError
from ..parallel import is_root
from .folder import check_out_dir, remove_old_file

__all__ = ["write_json", "prepare_file", "check_file_path", "prepare_out_dir"]


def write_json(data, path):
    """Write JSON atomically: a reader never sees a half-written file."""
    text = json.dumps(data, indent=1)
    if path == "-":
        sys.stdout.write(text + "\n")
        return
    directory = check_file_path(path)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=".json")
    mask = os.umask(0)
    os.umask(mask)
    os.fchmod(fd, 0o666 & ~mask)  # mkstemp's 0600 is for secrets, not for a result file
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text + "\n")
        os.replace(tmp, path)
    except OSError as exc:
        raise InputError(f"--json {path}: cannot be written ({exc.strerror})") from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def prepare_file(path, option="--json", example="result.json"):
    """:func:`check_file_path` before the solve, and remove an older file there.

    The command will write ``path``; if it fails (or is interrupted) the file of an
    earlier run must not be left looking like this run's result.  Also for the
    ``outline`` figure (``option="--png"``).
    """
    directory = check_file_path(path, option, example)
    if directory is not None and is_root():
        remove_old_file(path, f"{option} {path}: cannot replace the old file")
    return directory


def check_file_path(path, option="--json", example="result.json"):
    """The folder of a ``--json`` file (created); InputError if it cannot be written there.

    Called before any solve as well, so a bad path costs nothing.
    """
    if path == "-":
        return None
    if not path:
        raise InputError(f"{option}: empty path (give a file, or '-' for stdout)")
    if os.path.isdir(path):
        raise InputError(f"{option} {path}: is a folder; give a file name such as {path}/{example}")
    return check_out_dir(os.path.dirname(os.path.abspath(path)), option=f"{option} {path}: folder")


def prepare_out_dir(path, names):
    """The results folder of ``converge`` / ``chart``, checked before they compute.

    It was created only when the files were written, after the whole study or chart
    (``--out`` naming a file was then a traceback).  The command's own files of an
    earlier run are removed (rank 0): one that fails must not leave them looking like
    its result, nor a run without its figure leave the old figure beside new tables.
    """
    out = check_out_dir(path)
    for name in names if is_root() else ():
        remove_old_file(os.path.join(out, name), f"--out {path}: cannot remove the old {name}")
    return out
