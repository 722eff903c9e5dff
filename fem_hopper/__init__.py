"""fem_hopper: steady slow gravity flow of granular material through converging hoppers.

One physics (``materials``), three discretisations of the similarity equations
(``radial`` for right cones, ``spectral`` Chebyshev-Fourier on the spherical cap,
``fem`` finite elements on the cross-section) and one scene-to-result pipeline
(``scene`` -> ``solve`` -> ``solution`` -> ``post`` / output).

The Python API (see README, "Python API")::

    import fem_hopper
    sol = fem_hopper.solve("demos/square_mn.toml")      # a path, a dict or a Scene
    sol.probes([(0.0, 0.0), (0.2, 0.1)])                 # P, T, v at points of x3 = 1
    sol.wall()["normal_stress"]                          # s_N along the circumference
    sol.write("results/square")                          # the folder `fem-hopper run` writes

Importing the package is light: the names below are loaded on first use, so
``import fem_hopper`` never imports dolfinx, scipy or matplotlib.
"""

from ._dependencies import check_dependencies

__version__ = "0.1.0"  # the one definition: pyproject.toml and --version read it

__all__ = ["__version__", "solve", "load_scene", "scene_from_dict", "run_scene", "Scene",
           "Solution", "HopperError", "InputError"]

check_dependencies()

# public name -> (module, attribute), imported on first access (PEP 562)
_LAZY = {
    "solve": ("fem_hopper.api", "solve"),
    "load_scene": ("fem_hopper.api", "load_scene"),
    "run_scene": ("fem_hopper.api", "run_scene"),
    "scene_from_dict": ("fem_hopper.scene", "scene_from_dict"),
    "Scene": ("fem_hopper.scene", "Scene"),
    "Solution": ("fem_hopper.solution", "Solution"),
    "HopperError": ("fem_hopper.errors", "HopperError"),
    "InputError": ("fem_hopper.errors", "InputError"),
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        module, attribute = _LAZY[name]
        value = getattr(importlib.import_module(module), attribute)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'fem_hopper' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
