"""Plots: PNG of the requested size, not blank, and one checkable property each."""
import numpy as np
import pytest

iio = pytest.importorskip("imageio.v3")

from viz import plots


def load(path):
    img = iio.imread(path)[..., :3].astype(int)
    return img


def ink(img):
    return np.any(img < 235, axis=-1)


def bluish(img):  # the first data series (C0, tab:blue) in bars or lines
    return (img[..., 2] - img[..., 0] > 40) & (img[..., 2] > 120)


def check_png(path, size):
    img = load(path)
    assert img.shape[:2] == (size[1], size[0])
    assert 0.02 < ink(img).mean() < 0.9
    return img


def test_rose_ink_along_preferred_direction(tmp_path):
    rng = np.random.default_rng(0)
    theta = rng.vonmises(0.0, 3.0, 4000)  # normals near the horizontal
    size = (500, 500)
    fig = plots.plot_rose(theta, bins=36, model=lambda t: (1 + 0.5 * np.cos(2 * t)) / (2 * np.pi),
                          path=tmp_path / "rose.png", size=size)
    img = check_png(tmp_path / "rose.png", size)
    ax = fig.axes[0]
    cx, cy = ax.transData.transform((0.0, 0.0))
    rows, cols = np.mgrid[0:size[1], 0:size[0]]
    dx, dy = cols + 0.5 - cx, (size[1] - rows - 0.5) - cy
    ang = np.mod(np.arctan2(dy, dx), np.pi)  # both halves
    near = lambda a0: np.abs(np.angle(np.exp(2j * (ang - a0)))) < np.radians(20)  # noqa: E731
    blue = bluish(img)
    along, across = blue[near(0.0)].sum(), blue[near(np.pi / 2)].sum()
    assert along > 5 * across
    # the density integrates to one over the circle
    bars = [p for p in ax.patches]
    assert sum(p.get_height() for p in bars) * (2 * np.pi / 36) == pytest.approx(1.0)


def test_angle_histogram_shape_and_models(tmp_path):
    rng = np.random.default_rng(1)
    theta_a = rng.normal(np.radians(45), 0.2, 3000)  # mass on the right half
    size = (640, 480)
    iso = lambda t: np.full_like(t, 1 / np.pi)  # noqa: E731
    fig = plots.plot_angle_histogram(theta_a, models={"isotropic": iso, "arrays": ([-1, 1], [0.2, 0.2])},
                                     path=tmp_path / "a.png", size=size)
    img = check_png(tmp_path / "a.png", size)
    ax = fig.axes[0]
    x_mid = ax.transData.transform((0.0, 0.0))[0]
    blue = bluish(img)
    assert blue[:, int(x_mid):].sum() > 10 * blue[:, :int(x_mid)].sum()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["DEM", "isotropic", "arrays"]
    # x axis in degrees, histogram in density per radian
    assert ax.get_xlim() == pytest.approx((-90, 90))
    # several samples at once, wrapped into [-pi/2, pi/2)
    fig = plots.plot_angle_histogram({"a": theta_a + np.pi, "b": -theta_a}, degrees=False)
    assert len(fig.axes[0].patches) == 2


def test_branch_length_histogram(tmp_path):
    rng = np.random.default_rng(2)
    size = (600, 400)
    beta = lambda x: 72 * x * (1 - x) ** 7  # noqa: E731
    fig = plots.plot_branch_length(rng.beta(2, 8, 3000), bins=20, models={"beta": beta},
                                   path=tmp_path / "l.png", size=size)
    img = check_png(tmp_path / "l.png", size)
    x_mid = fig.axes[0].transData.transform((0.5, 0.0))[0]
    blue = bluish(img)
    assert blue[:, :int(x_mid)].sum() > 10 * blue[:, int(x_mid):].sum()


def test_stress_strain_two_axes(tmp_path):
    ea = np.linspace(0, 0.12, 100)
    q = 2e5 * np.tanh(60 * ea)
    ev = -0.5 * ea + 4 * ea**2
    size = (800, 500)
    fig = plots.plot_stress_strain(ea, q, ev, path=tmp_path / "s.png", size=size)
    check_png(tmp_path / "s.png", size)
    ax_q, ax_v = fig.axes
    (line,) = ax_q.get_lines()
    assert np.allclose(line.get_xdata(), 100 * ea) and np.allclose(line.get_ydata(), q / 1e3)
    assert np.allclose(ax_v.get_lines()[0].get_ydata(), 100 * ev)
    fig = plots.plot_stress_strain({"a2=1": (ea, q, ev), "a2=3": (ea, 1.2 * q)})
    assert len(fig.axes[0].get_lines()) == 2 and len(fig.axes[1].get_lines()) == 1


def test_vs_a2_series(tmp_path):
    a2 = [3.0, 1.0, 1.56, 2.25, 1.21]
    table = {"case 1": (a2, [0.2, 0.19, 0.15, 0.17, 0.16]),
             "case 2": {"a2": a2, "y": [0.21, 0.19, 0.16, 0.18, 0.17], "yerr": [0.01] * 5}}
    size = (640, 480)
    fig = plots.plot_porosity_vs_a2(table, path=tmp_path / "phi.png", size=size)
    check_png(tmp_path / "phi.png", size)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["case 1", "case 2"]
    xs = ax.get_lines()[0].get_xdata()
    assert np.all(np.diff(xs) > 0)  # joined in order of a2
    fig = plots.plot_moduli_vs_a2({"E1 DEM": (a2, np.full(5, 2e8))}, unit="MPa")
    assert np.allclose(fig.axes[0].get_lines()[0].get_ydata(), 200.0)
    assert "MPa" in fig.axes[0].get_ylabel()
