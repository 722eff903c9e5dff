"""Differences between two methods on the same scene (``fem-hopper compare``).

Both solutions are evaluated through the common :class:`~fem_hopper.solution.Solution`
interface at the scene's probes and on a polar grid over the cross-section, so the
comparison says nothing about how either was computed.
"""

import time

import numpy as np

from . import post
from .solve import solve

__all__ = ["compare_solutions", "compare_scene"]


def compare_solutions(a, b, shape, probes, grid=(25, 64)):
    """Relative differences of ``b`` against ``a``.

    Stresses are measured relative to ``max |P_a|``, velocities relative to
    ``|v3(0,0)| = 1`` (the contract's normalisation).

    Returns:
        dict with per-probe differences and grid norms (``P_max``, ``P_l2``, ``v_max``,
        ``v_l2``).
    """
    X, Y, _, _ = post.polar_grid(shape, *grid, inset=1e-9)
    fa, fb = a.evaluate(X, Y), b.evaluate(X, Y)
    Pa, Pb = post.mean_stress(fa["T"]), post.mean_stress(fb["T"])
    scale = np.max(np.abs(Pa))
    dP = (Pb - Pa) / scale
    dv = np.linalg.norm(fb["v"] - fa["v"], axis=-1)
    out = {
        "P_max": float(np.max(np.abs(dP))), "P_l2": float(np.sqrt(np.mean(dP**2))),
        "v_max": float(np.max(dv)), "v_l2": float(np.sqrt(np.mean(dv**2))),
        "probes": [],
    }
    if probes:
        pts = np.asarray(probes, dtype=float)
        pa, pb = a.evaluate(pts[:, 0], pts[:, 1]), b.evaluate(pts[:, 0], pts[:, 1])
        Pa, Pb = post.mean_stress(pa["T"]), post.mean_stress(pb["T"])
        for k, (x, y) in enumerate(pts):
            out["probes"].append({
                "X": float(x), "Y": float(y), "P_a": float(Pa[k]), "P_b": float(Pb[k]),
                "P_rel": float(abs(Pb[k] - Pa[k]) / abs(Pa[k])),
                "v_a": pa["v"][k].tolist(), "v_b": pb["v"][k].tolist(),
                "v_diff": float(np.linalg.norm(pb["v"][k] - pa["v"][k])),
            })
    return out


def compare_scene(scene, methods=None):
    """Solve ``scene`` by two methods and compare them.

    Args:
        methods: pair of method names; default ``("radial", "fe")`` for a vertical
            cone (the exact reference first) and ``("spectral", "fe")`` otherwise.
    """
    if methods is None:
        methods = ("radial", "fe") if scene.is_vertical_cone else ("spectral", "fe")
    sols, timings = [], {}
    for m in methods:
        t0 = time.perf_counter()
        sols.append(solve(scene, m))
        timings[m] = time.perf_counter() - t0
    n_rho, n_phi = scene["output"]["grid"]
    diff = compare_solutions(sols[0], sols[1], scene.shape(), scene.probes(),
                             grid=(n_rho, min(n_phi, 128)))
    return {"reference": methods[0], "method": methods[1], "seconds": timings,
            "info": {m: s.info for m, s in zip(methods, sols)}, "differences": diff}
