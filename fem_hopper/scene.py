"""Scene files: schema, defaults, validation and ``--set`` overrides.

A scene is a TOML file of tables (see ``docs/formats.md``).  :func:`load_scene` returns a
:class:`Scene` whose ``data`` is the *resolved* scene (every key present, defaults
filled in), the dict written back into ``summary.json``.  Unknown tables or keys and
impossible values raise :class:`~fem_hopper.errors.InputError` naming the key.

Method-specific tables (``[spectral]``, ``[fe]``) take their keys from the solvers'
option schemas (``spectral/options.py``, ``fem/options.py``), which import nothing
heavy, so validating a scene never loads dolfinx.
"""

import copy
import math

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Debian 12/13 ship 3.11+
    import tomli as tomllib

from .errors import InputError
from .limits import (MN_DELTA_MAX_DEG, P_MAX, P_MIN, THETA_W_MAX_DEG, TILT_MAX_DEG,
                     VM_DELTA_MAX_DEG, check_delta)
from .options import Option

__all__ = ["Scene", "load_scene", "read_scene_file", "scene_from_dict", "schema", "METHODS"]

METHODS = ("auto", "radial", "spectral", "fe")


def _finite(x):
    return isinstance(x, (int, float)) and math.isfinite(x)


def _probes_ok(v):
    return all(isinstance(p, (list, tuple)) and len(p) == 2 and all(_finite(c) for c in p) for p in v)


_HOPPER = {
    "shape": Option(str, "cone", "cross-section family", choices=("cone", "pnorm", "nozzle", "outline")),
    "theta_w_deg": Option(float, 30.0, "wall half-angle (cone), or mid-wall half-angle (pnorm)",
                          check=lambda x: 0 < x < THETA_W_MAX_DEG,
                          requirement=f"must lie in (0, {THETA_W_MAX_DEG:g}) degrees"),
    "p": Option(float, 20.0, "exponent of the p-norm family (eq. 43)",
                check=lambda x: P_MIN <= x <= P_MAX, requirement=f"must lie in [{P_MIN:g}, {P_MAX:g}]"),
    "ratio": Option(float, 0.5, "nozzle: small/large end radius ratio",
                    check=lambda x: 0 < x < 1, requirement="must lie in (0, 1)"),
    "offset": Option(float, 1.0, "nozzle: centre distance of the small end / large radius",
                     check=lambda x: x > 0, requirement="must be positive"),
    # shape = "outline": a CAD drawing of the cross-section (fem_hopper.geometry.cad)
    "file": Option(str, None, "outline: drawing (DXF, SVG, CSV/TXT, STEP/IGES/BREP), relative to the scene"),
    "units": Option(str, None, "outline: drawing units", choices=("mm", "cm", "m", "inch", "in", "ft")),
    "height": Option(float, None, "outline: height of the drawing plane above the apex (drawing units)",
                     check=lambda x: x > 0, requirement="must be positive"),
    "apex": Option(list, None, "outline: [x, y] of the apex's foot in the drawing plane",
                   check=lambda v: len(v) == 2 and all(_finite(c) for c in v),
                   requirement="must be [x, y]"),
    "outlet_file": Option(str, None, "outline: second section (outlet) of the same hopper"),
    "z_rim": Option(float, None, "outline: height of `file`'s section (with outlet_file)"),
    "z_outlet": Option(float, None, "outline: height of the outlet section (with outlet_file)"),
    "layer": Option(str, None, "outline: DXF layer holding the outline"),
    "spline": Option(bool, False, "outline: point lists are a periodic spline, not a polygon"),
    "corner_radius": Option(float, None, "outline: radius of fillets rounding every sharp corner "
                            "(drawing units): with wall friction some sharp corners make the "
                            "fields singular, and no mesh resolves them (e.g. 135 deg ones)",
                            check=lambda x: x > 0, requirement="must be positive"),
    "similarity_tol": Option(float, 1e-3, "outline: relative tolerance of the self-similarity check",
                             check=lambda x: 0 < x < 1, requirement="must lie in (0, 1)"),
    "tilt_deg": Option(float, 0.0, "tilt of the hopper axis from vertical, about e2",
                       check=lambda x: -TILT_MAX_DEG < x < TILT_MAX_DEG,
                       requirement=f"must lie in (-{TILT_MAX_DEG:g}, {TILT_MAX_DEG:g}) degrees"),
}

_MATERIAL = {
    "model": Option(str, "mn", "plasticity law: Matsuoka-Nakai or von Mises", choices=("mn", "vm")),
    "delta_deg": Option(float, 30.0, "angle of internal friction (mu = tan delta); von Mises below "
                        f"{VM_DELTA_MAX_DEG:g}, Matsuoka-Nakai up to {MN_DELTA_MAX_DEG:g} degrees",
                        check=lambda x: 0 < x < 90, requirement="must lie in (0, 90) degrees"),
    "mu": Option(float, None, "coefficient of internal friction tan(delta), instead of delta_deg",
                 check=lambda x: x > 0, requirement="internal friction must be positive"),
    "mu_w": Option(float, 0.3, "coefficient of wall friction",
                   check=lambda x: x >= 0, requirement="wall friction must not be negative"),
    "calibration": Option(str, "paper", "Matsuoka-Nakai constant: paper 9(1+mu^2) or triaxial 9+8mu^2",
                          choices=("paper", "triaxial")),
}

_SOLVER = {
    "method": Option(str, "auto", "auto | radial | spectral | fe", choices=METHODS),
    "quiet": Option(bool, False, "no progress messages on stderr"),
    "max_error": Option(float, 0.01, "an adaptive fe or spectral run that stops short of its target "
                        "with an estimated relative error of P or v above this is refused (exit 2, "
                        "nothing written) instead of reported with resolved = false",
                        check=lambda x: x > 0, requirement="must be positive"),
}

_RADIAL = {
    "points": Option(int, 101, "points of the reported radial profile",
                     check=lambda x: x >= 2, requirement="must be at least 2"),
}

_OUTPUT = {
    "probes": Option(list, [[0.0, 0.0]], "points (X, Y) of the plane x3 = 1 to report",
                     check=_probes_ok, requirement="must be a list of [X, Y] pairs of numbers"),
    # The next three default to false when the scene has an [output] table (compute only
    # what is asked) and to true when it has none (a complete result by default).
    "fields": Option(bool, False, "write fields for ParaView/pyvista (XDMF+HDF5, VTU); "
                     "default true when the scene has no [output] table"),
    "figures": Option(bool, False, "write PNG figures (paper Fig. 3/5 layout, Fig. 4 wall stress); "
                      "default true when the scene has no [output] table"),
    "wall": Option(bool, False, "sample the wall stresses along the circumference (wall_*.csv); "
                   "default true when the scene has no [output] table"),
    "compare_models": Option(bool, False, "solve both von Mises and Matsuoka-Nakai, side by side"),
    "grid": Option(list, [41, 128], "polar sampling grid [n_rho, n_phi] for fields and figures",
                   check=lambda v: len(v) == 2 and all(isinstance(n, int) and n >= 4 for n in v),
                   requirement="must be [n_rho, n_phi], integers >= 4"),
    "wall_points": Option(int, 256, "points along the circumference for wall stresses",
                          check=lambda n: n >= 8, requirement="must be at least 8"),
    "frame": Option(str, "hopper", "coordinates of field and wall files: hopper (plane x3 = 1, "
                    "apex at the origin) or drawing (a CAD outline's own frame and units, to "
                    "overlay the drawing)", choices=("hopper", "drawing")),
    "volume": Option(dict, None, "3-D hopper between two heights above the apex, "
                     "{z_outlet = ..., z_rim = ..., layers = 24} (metres with [units], else in "
                     "units of the section's height): volume_<model>.vtu",
                     check=lambda v: _volume_ok(v),
                     requirement="must be {z_outlet, z_rim[, layers]} with 0 < z_outlet < z_rim "
                     "and layers an integer >= 1"),
    "mass_flow": Option(bool, False, "add the mass-flow limit and margin to summary.json"),
}


def _volume_ok(v):
    if not set(v) <= {"z_outlet", "z_rim", "layers"} or not {"z_outlet", "z_rim"} <= set(v):
        return False
    z0, z1, n = v["z_outlet"], v["z_rim"], v.get("layers", 24)
    numbers = all(isinstance(z, (int, float)) and not isinstance(z, bool) and _finite(z)
                  for z in (z0, z1))
    return numbers and 0 < z0 < z1 and isinstance(n, int) and not isinstance(n, bool) and n >= 1

_UNITS = {
    "bulk_density": Option(float, 0.0, "bulk density [kg/m^3]; 0 means dimensionless results",
                           check=lambda x: x >= 0, requirement="must not be negative"),
    "gravity": Option(float, 9.81, "gravitational acceleration [m/s^2]",
                      check=lambda x: x > 0, requirement="must be positive"),
    "height": Option(float, 1.0, "height above the apex of the reported cross-section [m]",
                     check=lambda x: x > 0, requirement="must be positive"),
    "discharge": Option(float, 0.0, "mass discharge [kg/s]; sets the velocity scale (0: none)",
                        check=lambda x: x >= 0, requirement="must not be negative"),
}


def _method_schemas():
    # Imported lazily: the option modules are light, but keep scene import cheap.
    schemas = {}
    try:
        from .spectral.options import OPTIONS as spectral
        schemas["spectral"] = spectral
    except ImportError:
        pass
    try:
        from .fem.options import OPTIONS as fe
        schemas["fe"] = fe
    except ImportError:
        pass
    return schemas


def schema():
    """All tables and their options."""
    s = {"hopper": _HOPPER, "material": _MATERIAL, "solver": _SOLVER, "radial": _RADIAL,
         "output": _OUTPUT, "units": _UNITS}
    s.update(_method_schemas())
    from .massflow.options import OPTIONS as chart  # light: no solver imported
    s["chart"] = chart
    return s




def _coerce(key, opt, value):
    t = opt.type
    if t is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{key} = {value!r}: expected a number")
        value = float(value)
        if not math.isfinite(value):
            raise InputError(f"{key} = {value!r}: expected a finite number")
    elif t is int:
        if isinstance(value, bool) or not (isinstance(value, int) or
                                           (isinstance(value, float) and value.is_integer())):
            raise InputError(f"{key} = {value!r}: expected an integer")
        value = int(value)
    elif t is bool:
        if not isinstance(value, bool):
            raise InputError(f"{key} = {value!r}: expected true or false")
    elif t is str:
        if not isinstance(value, str):
            raise InputError(f"{key} = {value!r}: expected a string")
    elif t is list:
        if not isinstance(value, (list, tuple)):
            raise InputError(f"{key} = {value!r}: expected a list")
        value = list(value)
    elif t is dict:
        if not isinstance(value, dict):
            raise InputError(f"{key} = {value!r}: expected a table")
    if opt.choices is not None and value not in opt.choices:
        raise InputError(f"{key} = {value!r}: expected one of {', '.join(map(str, opt.choices))}")
    if opt.check is not None and not opt.check(value):
        raise InputError(f"{key} = {value!r}: {opt.requirement or 'invalid value'}")
    return value


def _parse_override(text):
    """``table.key=value`` with a TOML value (bare words are taken as strings)."""
    if "=" not in text:
        raise InputError(f"--set {text!r}: expected table.key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    if key.count(".") != 1:
        raise InputError(f"--set {text!r}: the key must be table.key, e.g. material.mu_w")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key.split("."), value


class Scene:
    """A validated scene.

    Attributes:
        data: the resolved scene (every table and key, defaults filled in).
    """

    def __init__(self, data, base_dir=".", warnings=()):
        self.data = data
        self.base_dir = base_dir
        #: keys given that do not apply to this scene (printed by the command line)
        self.warnings = list(warnings)
        self._section = None

    def __getitem__(self, table):
        return self.data[table]

    @property
    def method(self):
        return self.data["solver"]["method"]

    @property
    def quiet(self):
        return self.data["solver"]["quiet"]

    @property
    def mu_w(self):
        return self.data["material"]["mu_w"]

    @property
    def tilt_deg(self):
        return self.data["hopper"]["tilt_deg"]

    @property
    def is_vertical_cone(self):
        return self.data["hopper"]["shape"] == "cone" and self.tilt_deg == 0.0

    def material(self):
        from .materials import make_material
        m = self.data["material"]
        # the calibration is Matsuoka-Nakai's constant (kept for compare_models' MN copy)
        return make_material(m["model"], delta_deg=m["delta_deg"],
                             calibration=m["calibration"] if m["model"] == "mn" else None)

    def section(self):
        """The hopper's cross-section (cached): an analytic shape or a CAD outline.

        Both follow the protocol of :mod:`fem_hopper.geometry.section`; consumers ask it
        for ``planar_outline()`` (meshing, walls) or ``polar_shape()`` (polar methods).
        """
        if self._section is None:
            hopper = self.data["hopper"]
            if hopper["shape"] == "outline":
                from .geometry.cad import outline_from_table
                table = {k: v for k, v in hopper.items() if v is not None}
                self._section = outline_from_table(table, self.base_dir)
            else:
                from .geometry.shapes import make_shape
                self._section = make_shape(hopper)
        return self._section

    def outline(self):
        """The cross-section on the plane x3 = 1 as a PlanarOutline (any shape kind)."""
        return self.section().planar_outline()

    def shape(self):
        """The cross-section as ``theta < C(phi)``; outlines must be star-shaped."""
        return self.section().polar_shape()

    def is_star_shaped(self):
        return self.section().is_star_shaped()

    def gravity(self):
        from .frames import gravity_vector
        return gravity_vector(self.tilt_deg)

    def probes(self):
        return [tuple(p) for p in self.data["output"]["probes"]]

    def units(self):
        """:class:`fem_hopper.post.Units` when the scene gives a bulk density, else None."""
        u = self.data["units"]
        if u["bulk_density"] <= 0:
            return None
        from .post import Units
        return Units(u["bulk_density"], u["gravity"], u["height"], u["discharge"] or None)

    def with_material(self, model):
        """A copy of this scene for another plasticity law (model comparisons)."""
        data = copy.deepcopy(self.data)
        data["material"]["model"] = model
        try:
            check_delta(model, data["material"]["delta_deg"])
        except InputError as exc:
            raise InputError(f"output.compare_models: {exc}") from None
        return Scene(data, self.base_dir, self.warnings)


def scene_from_dict(raw, overrides=(), base_dir="."):
    """Validate a scene given as a dict (e.g. parsed TOML) plus ``--set`` overrides."""
    if not isinstance(raw, dict):
        raise InputError("scene: expected a table of tables")
    raw = copy.deepcopy(raw)
    for text in overrides:
        (table, key), value = _parse_override(text)
        raw.setdefault(table, {})
        if not isinstance(raw[table], dict):
            raise InputError(f"--set {text!r}: {table} is not a table")
        raw[table][key] = value
    sch = schema()
    out = {}
    for table, entries in raw.items():
        if table not in sch:
            raise InputError(f"scene: unknown table [{table}] (known: {', '.join(sch)})")
        if not isinstance(entries, dict):
            raise InputError(f"scene: [{table}] must be a table")
        for key in entries:
            if key not in sch[table]:
                raise InputError(
                    f"scene: unknown key {table}.{key} (known: {', '.join(sch[table])})")
    for table, options in sch.items():
        given = raw.get(table, {})
        out[table] = {}
        for key, opt in options.items():
            if key in given:
                out[table][key] = _coerce(f"{table}.{key}", opt, given[key])
            else:
                out[table][key] = copy.deepcopy(opt.default)
    mat = out["material"]
    if mat["mu"] is not None:
        if "delta_deg" in raw.get("material", {}):
            raise InputError("material.mu: give either delta_deg or mu, not both")
        mat["delta_deg"] = math.degrees(math.atan(mat["mu"]))
    mat["mu"] = math.tan(math.radians(mat["delta_deg"]))
    if "output" not in raw:
        for key in ("fields", "figures", "wall"):
            out["output"][key] = True
    check_delta(mat["model"], mat["delta_deg"])
    if mat["model"] == "vm" and mat["calibration"] != "paper" and not out["output"]["compare_models"]:
        raise InputError(f"material.calibration = {mat['calibration']!r} applies to Matsuoka-Nakai "
                         "only (model = 'vm')")
    if out["hopper"]["shape"] == "outline":
        for key in ("file", "units"):
            if out["hopper"][key] is None:
                raise InputError(f"hopper.{key} missing: shape = 'outline' needs a drawing and its units")
    from .scene_checks import unused_keys
    return Scene(out, base_dir, unused_keys(raw, out))


def read_scene_file(path):
    """The raw table of a scene file; InputError naming why it cannot be read."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except FileNotFoundError:
        raise InputError(f"scene file {path}: not found") from None
    except IsADirectoryError:
        raise InputError(f"scene file {path}: is a folder, not a TOML file") from None
    except OSError as exc:
        raise InputError(f"scene file {path}: cannot be read ({exc.strerror})") from None
    if data.startswith(b"\xef\xbb\xbf"):
        raise InputError(f"scene file {path}: starts with a UTF-8 byte-order mark (BOM), which "
                         "TOML does not allow; save it as UTF-8 without BOM")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise InputError(f"scene file {path}: not UTF-8 text (byte {data[exc.start]:#04x} on line "
                         f"{line}); TOML files must be UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"scene file {path}: not valid TOML ({exc})") from None


def load_scene(path, overrides=()):
    """Read and validate a scene file."""
    import os

    raw = read_scene_file(path)
    scene = scene_from_dict(raw, overrides, base_dir=os.path.dirname(os.path.abspath(path)))
    if not raw and not overrides:
        scene.warnings.insert(0, f"scene file {path} is empty: solving the default scene "
                              "(a 30 degree Matsuoka-Nakai cone)")
    return scene
