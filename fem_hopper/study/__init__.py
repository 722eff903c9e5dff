"""Convergence studies of one scene (``fem-hopper converge``).

* :mod:`.plan`: the resolution ladders (FE mesh sizes per degree, spectral grids);
* :mod:`.measure`: errors of a solution against a reference, fitted rates;
* :mod:`.runs`: every mesh and grid solved once (shared FE meshes whose P(k+1) level is
  the P(k) estimate's companion, the spectral grids chained on the estimate's grid);
* :mod:`.reference`: the most accurate solution the scene admits, with its own estimate;
* :mod:`.converge`: running the ladders under a time budget, with progress;
* :mod:`.files`: ``convergence.json``, ``.csv``, ``.md``; :mod:`.plot`: ``convergence.png``.
"""

__all__ = ["converge_scene", "write_study", "QUANTITIES"]

from .measure import QUANTITIES  # noqa: E402


def __getattr__(name):
    # Lazy: the command line's --help must not import the solvers.
    if name == "converge_scene":
        from .converge import converge_scene
        return converge_scene
    if name == "write_study":
        from .files import write_study
        return write_study
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
