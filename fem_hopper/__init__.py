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

Importing the package is light: it loads the standard library only (numpy, dolfinx,
scipy and matplotlib are imported when a solve or an output needs them).  So it does
not fail when a required module is missing: the command line (``fem-hopper``,
``python -m fem_hopper``) says so in one line with exit status 2, and the API's
functions raise a one-line ImportError (:func:`~fem_hopper._dependencies.check_dependencies`)
before they use it.  (An ImportError raised by the package's import itself came before
any handler of the command line could catch it: a traceback.)
"""

from ._dependencies import check_dependencies

__version__ = "0.1.0"  # the one definition: pyproject.toml and --version read it

__all__ = ["__version__", "solve", "load_scene", "scene_from_dict", "run_scene", "Scene",
           "Solution", "load_checkpoint", "evaluate_function", "HopperError",
           "InputError"]

# The submodule fem_hopper.solve (method choice) is loaded first, so that binding the API
# function to the name ``solve`` below is not undone when the submodule is imported
# later.  These modules need only the standard library.
from . import solve as _method_choice  # noqa: E402,F401
from .api import load_scene, run_scene, solve  # noqa: E402
from .errors import HopperError, InputError  # noqa: E402
from .scene import Scene, scene_from_dict  # noqa: E402

# public name -> (module, attribute), imported on first access (PEP 562): needs numpy
_LAZY = {
    "Solution": ("fem_hopper.solution", "Solution"),
    "load_checkpoint": ("fem_hopper.fem.checkpoint", "load_checkpoint"),  # need dolfinx
    "evaluate_function": ("fem_hopper.fem.checkpoint", "evaluate_function"),
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        check_dependencies()
        module, attribute = _LAZY[name]
        value = getattr(importlib.import_module(module), attribute)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'fem_hopper' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
