"""fem_hopper: steady slow gravity flow of granular material through converging hoppers.

One physics (``materials``), three discretisations of the similarity equations
(``radial`` for right cones, ``spectral`` Chebyshev-Fourier on the spherical cap,
``fem`` finite elements on the cross-section) and one scene-to-result pipeline
(``scene`` -> ``solve`` -> ``solution`` -> ``post`` / output).
"""

__version__ = "0.1.0"
