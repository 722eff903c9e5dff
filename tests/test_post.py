"""Post-processing on synthetic solutions whose derived quantities are known by hand."""

import math

import numpy as np
import pytest

from fem_hopper import post
from fem_hopper.geometry.shapes import Cone, PNorm
from fem_hopper.materials import make_material
from fem_hopper.solution import Solution, polar_flow_rate


class Swirl(Solution):
    """T_bar = diag(a, a, b); v3 = -1 with ray velocity from psi = c (1 - rho^2 / R^2)."""

    method = "synthetic"

    def __init__(self, R, a=0.3, b=0.2, c=0.01):
        super().__init__(make_material("mn", delta_deg=30))
        self.R, self.a, self.b, self.c = R, a, b, c

    def psi(self, X, Y):
        return self.c * (1 - (X**2 + Y**2) / self.R**2)

    def flow_rate(self):  # v3 = -1 on the disc of radius R
        return math.pi * self.R**2

    def evaluate(self, X, Y):
        X, Y = np.asarray(X, float), np.asarray(Y, float)
        w1 = -2 * self.c * Y / self.R**2   # d psi / dY
        w2 = 2 * self.c * X / self.R**2    # -d psi / dX
        v = np.stack([w1 - X, w2 - Y, -np.ones_like(X)], axis=-1)
        T = np.zeros(X.shape + (3, 3))
        T[..., 0, 0] = T[..., 1, 1] = self.a
        T[..., 2, 2] = self.b
        return {"T": T, "v": v, "L": np.ones_like(X)}


def test_stream_function_by_ray_integration():
    shape = Cone(30)
    sol = Swirl(shape.rho(0.0))
    f = post.sample_polar(sol, shape, n_rho=31, n_phi=16, inset=0.0)
    exact = sol.psi(f["X"], f["Y"])
    # the integrand is linear in rho: the trapezoid rule is exact
    assert np.max(np.abs(f["psi"] - exact)) < 1e-14
    assert f["P"].shape == (31, 16) and np.allclose(f["P"], (2 * 0.3 + 0.2) / 3)


def test_secondary_speed_vanishes_for_radial_flow():
    X, Y = np.array([0.1, -0.3]), np.array([0.2, 0.05])
    r = np.sqrt(1 + X**2 + Y**2)
    v = -np.stack([X, Y, np.ones_like(X)], axis=-1) / r[:, None] ** 3
    assert np.max(post.secondary_speed(X, Y, v)) < 1e-15
    assert np.max(np.abs(post.ray_velocity(X, Y, v))) < 1e-16


def test_wall_normal_stress_by_hand():
    shape = Cone(30)
    sol = Swirl(shape.rho(0.0), a=0.3, b=0.2)
    w = post.sample_wall(sol, shape, n=32, inset=0.0)
    # N = (cos phi cos tw, sin phi cos tw, sin tw) up to sign: s_N = a cos^2 + b sin^2
    tw = math.radians(30)
    expected = 0.3 * math.cos(tw) ** 2 + 0.2 * math.sin(tw) ** 2
    assert np.allclose(w["normal_stress"], expected, rtol=1e-13)
    assert np.allclose(w["normal_stress_unit_r"], expected * math.cos(tw), rtol=1e-13)
    # interior normal points inward (toward the axis) and up the wall
    assert np.all(np.sum(w["N"][:, :2] * np.column_stack([w["X"], w["Y"]]), axis=1) < 0)
    # 32 equally spaced wall points: the perimeter of the inscribed regular 32-gon
    assert math.isclose(w["perimeter"], 64 * math.tan(tw) * math.sin(math.pi / 32), rel_tol=1e-13)


class NarrowPeaks(Solution):
    """Isotropic stress ``T = p I`` (so ``s_N = p`` on any wall) with two azimuthal bumps:
    a wide one of height 0.9 and a narrow one of height 1 between even wall samples."""

    method = "synthetic"
    narrow_at, wide_at = 0.1234, -2.0

    def __init__(self):
        super().__init__(make_material("mn", delta_deg=30))

    def mean_stress(self, X, Y):
        phi = np.arctan2(Y, X)
        bump = lambda centre, width: np.exp(-(np.angle(np.exp(1j * (phi - centre))) / width) ** 2)  # noqa: E731
        return 1.0 + 0.9 * bump(self.wide_at, 0.3) + bump(self.narrow_at, 0.003)

    def evaluate(self, X, Y):
        X, Y = np.asarray(X, float), np.asarray(Y, float)
        T = self.mean_stress(X, Y)[..., None, None] * np.eye(3)
        v = np.stack([-X, -Y, -np.ones_like(X)], axis=-1)
        return {"T": T, "v": v, "L": np.ones_like(X)}


@pytest.mark.parametrize("section", [Cone(30), PNorm(30, 20)], ids=["cone", "square"])
def test_peak_wall_stress_is_located_between_samples(section):
    sol = NarrowPeaks()
    sampled = post.sample_wall(sol, section, n=512)["normal_stress"].max()
    peak = post.peak_wall_normal_stress(sol, section, n=512)
    # the even samples read the wide bump; the narrow, higher one lies between them
    assert sampled < 1.95
    assert abs(peak["value"] - 2.0) < 1e-9
    assert abs(peak["phi"] - sol.narrow_at) < 1e-5
    assert math.isclose(math.hypot(peak["X"], peak["Y"]), section.rho(peak["phi"]), rel_tol=1e-6)


def test_flow_rate_is_area_for_unit_downflow():
    shape = PNorm(30, 8)
    sol = Swirl(0.5)
    phi = np.linspace(-np.pi, np.pi, 4096, endpoint=False)
    area = 0.5 * np.mean(shape.rho(phi) ** 2) * 2 * np.pi
    assert math.isclose(polar_flow_rate(sol, shape), area, rel_tol=1e-10)


def test_units_by_hand():
    u = post.Units(bulk_density=1500.0, gravity=9.81, height=2.0, discharge=30.0)
    assert math.isclose(u.stress_kpa(1.0), 1500 * 9.81 * 2 / 1000)
    # Q = 0.5 (dimensionless): c = 30 / (1500 * 0.5) = 0.04 m^3/s; at h = 2: 0.01 m/s
    assert math.isclose(u.velocity_scale(0.5), 0.01)
    from fem_hopper.errors import InputError
    with pytest.raises(InputError, match="units.bulk_density"):
        post.Units(bulk_density=-1.0)


def test_results_folder(tmp_path):
    from fem_hopper.output.results import write_results
    from fem_hopper.scene import scene_from_dict

    scene = scene_from_dict({"units": {"bulk_density": 1600.0, "height": 1.5}})
    shape = scene.shape()
    sol = Swirl(shape.rho(0.0))
    files = write_results(scene, {"mn": sol}, tmp_path / "out")
    names = set(files)
    for name in ("summary.json", "summary.txt", "flow.png", "wall.png", "wall_mn.csv",
                 "fields_mn.xdmf", "fields_mn.h5", "fields_mn.vtu"):
        assert name in names and (tmp_path / "out" / name).exists()
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".partial")]
    import json
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["probes"][0]["P"] == pytest.approx((0.6 + 0.2) / 3)
    assert summary["units"]["probe_P_kPa"][0] == pytest.approx(summary["probes"][0]["P"] * 1600 * 9.81 * 1.5 / 1e3)
    # The XDMF fields read back equal the solution's values
    import h5py
    with h5py.File(tmp_path / "out" / "fields_mn.h5") as h5:
        pts = h5["mesh/geometry"][...]
        P = h5["fields/P"][...]
        v = h5["fields/v"][...]
        psi = h5["fields/psi"][...]
    ref = sol.evaluate(pts[:, 0], pts[:, 1])
    assert np.allclose(pts[:, 2], 1.0)
    assert np.allclose(P, np.trace(ref["T"], axis1=1, axis2=2) / 3)
    assert np.allclose(v, ref["v"])
    assert np.max(np.abs(psi - sol.psi(pts[:, 0], pts[:, 1]))) < 1e-8
    # pyvista reads both formats
    pyvista = pytest.importorskip("pyvista")
    grid = pyvista.read(tmp_path / "out" / "fields_mn.vtu")
    assert np.allclose(grid.point_data["P"], P)
    # the XDMF through meshio (pyvista's own XDMF reader insists on a time step)
    xdmf = pytest.importorskip("meshio").read(tmp_path / "out" / "fields_mn.xdmf")
    assert np.allclose(xdmf.point_data["P"], P)
    assert len(xdmf.cells_dict["triangle"]) == grid.n_cells
    # figures are non-trivial images
    import matplotlib.image as mpimg
    img = mpimg.imread(tmp_path / "out" / "flow.png")
    assert img.shape[0] > 500 and img[..., :3].std() > 0.1
