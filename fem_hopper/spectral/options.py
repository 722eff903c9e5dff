"""Scene options of the ``[spectral]`` table (light: imported by the scene validator)."""

from ..options import Option

__all__ = ["OPTIONS", "DEFAULT_TARGET_ERROR", "DEFAULT_MAX_UNKNOWNS", "GUESSES"]

DEFAULT_TARGET_ERROR = 1e-6
DEFAULT_MAX_UNKNOWNS = 12_000
GUESSES = ("radial", "generic")


def _odd_positive(x):
    return x >= 1 and x % 2 == 1


OPTIONS = {
    "n_theta": Option(int, None, "Chebyshev-Gauss-Radau nodes N in the polar direction Theta "
                      "(default: chosen for target_error)",
                      check=lambda x: 4 <= x <= 200, requirement="must lie in [4, 200]"),
    "n_phi": Option(int, None, "Fourier nodes M over the smallest azimuthal period, odd "
                    "(default: chosen for target_error)",
                    check=_odd_positive, requirement="must be an odd positive integer"),
    "target_error": Option(float, DEFAULT_TARGET_ERROR,
                           "relative accuracy of P, v and the peak wall stress that the grid is "
                           "chosen for (the estimate is reported also on a given grid)",
                           check=lambda x: 0 < x < 1, requirement="must lie in (0, 1)"),
    "max_unknowns": Option(int, DEFAULT_MAX_UNKNOWNS,
                           "budget of the adaptive choice: unknowns of the largest grid solved "
                           "(the error estimate's grid included)",
                           check=lambda x: x >= 500, requirement="must be at least 500"),
    "guess": Option(str, "radial", "Newton's start: the radial solution of the mean cone, or a "
                    "generic state from the material alone (an independent check on cones)",
                    choices=GUESSES),
    "tol": Option(float, 1e-12, "Newton tolerance on the max-norm of the scaled residual",
                  check=lambda x: 0 < x < 1e-3, requirement="must lie in (0, 1e-3)"),
    "max_iterations": Option(int, 30, "Newton steps allowed per solve (a direct attempt before "
                             "continuation stops at 12, each continuation step at 10)",
                             check=lambda x: x >= 1, requirement="must be at least 1"),
    "continuation": Option(bool, True, "continue in p / shape / tilt when the direct solve fails"),
    "phi_stretch": Option(float, 0.0, "corner clustering kappa of the azimuth nodes (0 = auto, 1 = none); "
                      "for the nozzle 0 = map flat at the tangent points, 1 = plain Fourier",
                          check=lambda x: x == 0 or x >= 1, requirement="must be 0 (auto) or >= 1"),
    "theta_stretch": Option(float, -1.0, "wall clustering gamma of the polar nodes (negative = auto, 0 = none)",
                            check=lambda x: x <= 10, requirement="must be negative (auto) or in [0, 10]"),
    "symmetry": Option(str, "auto", "symmetry reduction: auto (all of the scene's), rotation, mirror, none",
                       choices=("auto", "rotation", "mirror", "none")),
}
