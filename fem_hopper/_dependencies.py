"""The runtime dependencies, checked when the package is imported.

A missing module is reported in one line naming the package to install, instead of a
traceback from deep inside a solver.  The check only looks the modules up
(``importlib.util.find_spec``); nothing heavy is imported.
"""

import importlib.util

__all__ = ["REQUIRED", "OPTIONAL", "check_dependencies", "missing"]

# module -> where it comes from (Debian package, or PyPI for the pip-installed ones);
# pyproject.toml declares the same list.
REQUIRED = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "matplotlib": "python3-matplotlib",
}
# needed only by some methods or outputs: reported when they are used
OPTIONAL = {
    "dolfinx": "python3-dolfinx (fe method)",
    "gmsh": "python3-gmsh (fe method, meshing)",
    "h5py": "python3-h5py (XDMF field files)",
    "pyvista": "pyvista from PyPI (VTU/VTP field files)",
    "ezdxf": "ezdxf from PyPI (DXF outlines)",
    "svgelements": "svgelements from PyPI (SVG outlines)",
    "meshio": "python3-meshio (optional: reading the XDMF files back)",
    "tqdm": "python3-tqdm (optional: progress bars)",
}


def missing(modules):
    """The modules of ``modules`` that cannot be imported."""
    return [m for m in modules if importlib.util.find_spec(m) is None]


def check_dependencies():
    """Raise a one-line ImportError when a required module is missing."""
    absent = missing(REQUIRED)
    if absent:
        names = ", ".join(f"{m} ({REQUIRED[m]})" for m in absent)
        raise ImportError(f"fem_hopper needs {names}: run 'make setup' or install them")
