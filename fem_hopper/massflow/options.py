"""Scene options of the ``[chart]`` table (light: imported by the scene validator)."""

from ..limits import THETA_W_MAX_DEG
from ..options import Option
from .memory import DEFAULT_MAX_MEMORY_GB

__all__ = ["OPTIONS"]


def _numbers(v):
    return isinstance(v, list) and len(v) > 0 and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)


OPTIONS = {
    "shapes": Option(list, ["cone", "square:20"], "section families: cone, square:P, rect:A[:P], outline:PATH[:UNITS]",
                     check=lambda v: isinstance(v, list) and v and all(isinstance(x, str) for x in v),
                     requirement="must be a list of strings"),
    "models": Option(list, ["vm", "mn"], "laws: vm, mn",
                     check=lambda v: isinstance(v, list) and v and all(x in ("vm", "mn") for x in v),
                     requirement="must be a list of 'vm' / 'mn'"),
    "deltas_deg": Option(list, [30.0], "angles of internal friction",
                         check=lambda v: _numbers(v) and all(0 < x < 90 for x in v),
                         requirement="must be a list of angles in (0, 90) degrees"),
    "theta_w_deg": Option(list, [10.0, 20.0, 30.0, 40.0], "wall half-angles of the curve points",
                          check=lambda v: _numbers(v) and all(0 < x < THETA_W_MAX_DEG for x in v),
                          requirement=f"must be a list of angles in (0, {THETA_W_MAX_DEG:g}) degrees"),
    "tol": Option(float, 1e-4, "the limit mu_w* is located to this width",
                  check=lambda x: 0 < x < 0.1, requirement="must lie in (0, 0.1)"),
    "n_theta": Option(int, 14, "spectral grid of the 2-D sections: polar nodes",
                      check=lambda x: 4 <= x <= 60, requirement="must lie in [4, 60]"),
    "n_phi": Option(int, 21, "spectral grid of the 2-D sections: azimuth nodes (odd)",
                    check=lambda x: x >= 1 and x % 2 == 1, requirement="must be odd and positive"),
    "max_memory_gb": Option(float, DEFAULT_MAX_MEMORY_GB,
                            "refuse 2-D sections whose spectral grids need more memory (GB, estimated "
                            "before any solve)", check=lambda x: x > 0, requirement="must be positive"),
    "jobs": Option(int, 0, "worker processes computing curves side by side (0: every core this "
                   "process may use; 1 under mpirun)", check=lambda x: 0 <= x <= 256,
                   requirement="must lie in [0, 256] (0: every core)"),
}
