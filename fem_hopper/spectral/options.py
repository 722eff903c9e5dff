"""Scene options of the ``[spectral]`` table (light: imported by the scene validator)."""

from ..options import Option

__all__ = ["OPTIONS"]


def _odd_positive(x):
    return x >= 1 and x % 2 == 1


OPTIONS = {
    "n_theta": Option(int, 26, "Chebyshev-Gauss-Radau nodes N in the polar direction Theta",
                      check=lambda x: 4 <= x <= 200, requirement="must lie in [4, 200]"),
    "n_phi": Option(int, 45, "Fourier nodes M over the smallest azimuthal period (odd)",
                    check=_odd_positive, requirement="must be an odd positive integer"),
    "tol": Option(float, 1e-12, "Newton tolerance on the max-norm of the scaled residual",
                  check=lambda x: 0 < x < 1e-3, requirement="must lie in (0, 1e-3)"),
    "max_iterations": Option(int, 30, "Newton steps allowed per solve",
                             check=lambda x: x >= 1, requirement="must be at least 1"),
    "continuation": Option(bool, True, "continue in p / shape / tilt when the direct solve fails"),
    "phi_stretch": Option(float, 0.0, "corner clustering kappa of the azimuth nodes (0 = auto, 1 = none); "
                      "for the nozzle 0 = map flat at the tangent points, 1 = plain Fourier",
                          check=lambda x: x == 0 or x >= 1, requirement="must be 0 (auto) or >= 1"),
    "theta_stretch": Option(float, -1.0, "wall clustering gamma of the polar nodes (negative = auto, 0 = none)",
                            check=lambda x: x < 0 or x <= 10, requirement="must be negative (auto) or in [0, 10]"),
    "symmetry": Option(str, "auto", "symmetry reduction: auto (all of the scene's), rotation, mirror, none",
                       choices=("auto", "rotation", "mirror", "none")),
}
