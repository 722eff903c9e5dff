"""Figures: 200 dpi PNG plus PDF, azimuth wrap, units on the wall plot."""

import matplotlib.image as mpimg
import numpy as np

import fem_hopper
from fem_hopper import post
from fem_hopper.output import figures


def test_azimuth_wrap_breaks_the_line():
    # an outline whose loop starts at phi = 90 deg: phi runs 90 .. 180, -180 .. 90
    phi = np.degrees(np.angle(np.exp(1j * np.linspace(0.5 * np.pi, 2.5 * np.pi, 9, endpoint=False))))
    x, y = figures._wrapped(phi, np.arange(9.0), 180.0)
    assert np.isnan(x).sum() == 1 and np.all(np.abs(np.diff(x[np.isfinite(x)][:3])) < 180)
    finite = np.isfinite(x)
    segments = np.split(x, np.where(~finite)[0])
    assert all(np.all(np.abs(np.diff(seg[np.isfinite(seg)])) <= 180) for seg in segments)


def test_figures_png_at_200_dpi_and_pdf(tmp_path):
    scene = fem_hopper.load_scene({"units": {"bulk_density": 1600.0, "height": 2.0}})
    shape = scene.shape()
    sols = [fem_hopper.solve(scene, overrides=[f'material.model="{m}"']) for m in ("vm", "mn")]
    samples = [post.sample_polar(s, shape, 9, 32) for s in sols]
    files = figures.flow_figure(samples, str(tmp_path / "flow.png"), titles=["vm", "mn"])
    assert [f[-3:] for f in files] == ["png", "pdf"]
    img = mpimg.imread(tmp_path / "flow.png")
    assert img.shape[1] == round((3.4 * 2 + 1.6) * figures.DPI)  # figure inches x 200 dpi
    walls = [s.wall(n=64) for s in sols]
    files = figures.wall_figure(walls, str(tmp_path / "wall.png"), titles=["vm", "mn"],
                                units=scene.units())
    assert (tmp_path / "wall.pdf").stat().st_size > 1000
    assert mpimg.imread(tmp_path / "wall.png").shape[1] == 10 * figures.DPI
