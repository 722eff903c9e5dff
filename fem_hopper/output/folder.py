"""The results folder before a run: is it usable, and what a previous run left there.

``fem-hopper run`` checks ``--out`` before it reads the scene or solves anything (an
unusable folder found after a long solve wastes the solve), and removes the files an
earlier run wrote there, so a run that fails or is interrupted leaves no result at
all rather than an old one beside new files.  The new files are staged and moved in
by :func:`fem_hopper.output.results.write_results`, ``summary.json`` last.
"""

import fnmatch
import os

from ..errors import InputError

__all__ = ["RESULT_PATTERNS", "check_out_dir", "clear_results", "remove_old_file"]

#: Every file name a run writes (``output/results.py``, ``output/fields.py``); a test
#: checks that each file of a full results folder matches one of them.
RESULT_PATTERNS = ("summary.json", "summary.txt", "wall_*.csv", "wall_*.vtp", "fields_*.xdmf",
                   "fields_*.h5", "fields_*.vtu", "fields_*.pvtu", "fields_*_P*.pvd", "solution_*.npz",
                   "volume_*.vtu", "flow.png", "flow.pdf", "wall.png", "wall.pdf")


def check_out_dir(path, option="--out"):
    """Create ``path`` if needed and make sure files can be written in it.

    Raises:
        InputError: empty path, an existing file, a file on the way, no permission.
    """
    path = os.fspath(path)  # demos and tests pass pathlib paths
    if not path or not path.strip():
        raise InputError(f"{option}: empty path (give the results folder)")
    full = os.path.abspath(path)
    if os.path.exists(full) and not os.path.isdir(full):
        raise InputError(f"{option} {path}: is an existing file, not a folder")
    parent = full
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise InputError(f"{option} {path}: {parent} is a file, so the folder cannot be created")
    try:
        os.makedirs(full, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot create the folder ({exc.strerror})") from None
    if not os.access(full, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path}: the folder is not writable (permission denied)")
    return full


def clear_results(path):
    """Remove what an earlier run wrote into ``path`` (only the result files).

    Returns:
        the names removed.
    """
    removed = []
    for name in sorted(os.listdir(path)):
        if any(fnmatch.fnmatch(name, pattern) for pattern in RESULT_PATTERNS):
            target = os.path.join(path, name)
            if remove_old_file(target, f"--out {path}: cannot remove the old {name}"):
                removed.append(name)
    return removed


def remove_old_file(target, failure):
    """Remove ``target`` if it is a file (True when it was); InputError ``failure (reason)``."""
    if not os.path.isfile(target):
        return False
    try:
        os.remove(target)
    except OSError as exc:
        raise InputError(f"{failure} ({exc.strerror})") from None
    return True
