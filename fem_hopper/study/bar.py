"""Progress of a study on stderr: a tqdm bar in seconds with the time left, if available.

The bar counts predicted seconds (each level's cost is extrapolated from the ladder
solved so far, :func:`~.plan.predicted_seconds`), so its time left follows the
growing cost of fine levels rather than an average per level.  It is the study's one
progress channel: the command's closing lines (the reference, the files written) go
through :meth:`StudyProgress.note` too, and the solvers' own progress lines are off
while it runs.  Silent under ``--quiet`` and when stderr is not a terminal; without
tqdm (Debian's python3-tqdm) it prints one line per level with the time left instead.
Warnings (``fem-hopper: warning:``) are not progress and are not silenced.
"""

import sys

__all__ = ["StudyProgress"]


class StudyProgress:
    """Progress of the remaining levels of a study.

    Args:
        quiet: print nothing.
    """

    def __init__(self, quiet=False):
        self.enabled = not quiet and sys.stderr.isatty()
        self._bar = None
        self._done = 0.0
        if self.enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self._bar = tqdm(total=1.0, file=sys.stderr, unit="s", dynamic_ncols=True,
                                 bar_format="{desc} {percentage:3.0f}%|{bar}| {elapsed} elapsed, "
                                            "about {remaining} left")

    def start(self, label, remaining):
        """A level begins; ``remaining`` = predicted seconds of it and the rest (or None)."""
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.set_description_str(f"converge: {label}")
            if remaining is not None:
                self._bar.total = max(self._done + remaining, self._done + 1e-9)
            self._bar.refresh()
        else:
            left = "" if remaining is None else f"; about {remaining:.0f} s left"
            print(f"[fem-hopper] converge: {label}{left}", file=sys.stderr, flush=True)

    def finish(self, seconds):
        """The level just started took ``seconds``."""
        self._done += seconds
        if self._bar is not None:
            self._bar.n = min(self._done, self._bar.total)
            self._bar.refresh()

    def note(self, message):
        """One line of the study's progress (below the bar, if any)."""
        if not self.enabled:
            return
        line = f"[fem-hopper] converge: {message}"
        if self._bar is not None:
            self._bar.write(line, file=sys.stderr)
        else:
            print(line, file=sys.stderr, flush=True)

    def close(self):
        if self._bar is not None:
            self._bar.close()
            self._bar = None
