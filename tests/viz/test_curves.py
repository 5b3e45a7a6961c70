"""Headless curve plots and side-by-side pictures: each writes a PNG of the announced size
whose content shows what it plots (colours where the data put them)."""

import numpy as np
import pytest
from matplotlib.image import imread

from specgeo import Mesh
from specgeo.correspondence import PointMap
from specgeo.datasets import icosphere, sphere_eigenvalues
from specgeo.errors import InputError
from specgeo.viz import pushed_values, render_map, transferred_colors
from specgeo.viz.compare import map_texture, render_comparison, render_map_transfer
from specgeo.viz.curves import plot_cumulative_error, plot_curves, plot_rate_distortion, plot_weyl


def _ink(img):
    """Fraction of non-white pixels."""
    return float((img[..., :3] < 0.9).any(axis=2).mean())


def _coloured(img):
    """Pixels whose RGB channels differ (not grey, white or black)."""
    return np.ptp(img[..., :3], axis=2) > 0.15


def test_weyl_plot(tmp_path):
    p = tmp_path / "weyl.png"
    lam = sphere_eigenvalues(100)
    fig = plot_weyl(lam, 4 * np.pi, p, size=(5, 3.5), dpi=80)
    img = imread(p)
    assert img.shape[:2] == (280, 400) and 0.02 < _ink(img) < 0.5
    ax = fig.axes[0]
    step, line = ax.lines[0], ax.lines[1]
    # N(λ_i) = i; the asymptote A λ / 4π with A = 4π is the diagonal N = λ
    np.testing.assert_allclose(step.get_ydata(), np.arange(1, 101))
    np.testing.assert_allclose(line.get_ydata(), line.get_xdata())
    with pytest.raises(ValueError, match="area"):
        plot_weyl(lam, -1.0)


def test_rate_distortion_and_curves(tmp_path):
    p = tmp_path / "rd.png"
    fig = plot_rate_distortion({"spectral": ([1, 2, 4], [1e-2, 5e-3, 1e-3]),
                                "plain": ([12, 24], [1e-2, 1e-3])}, p)
    assert fig.axes[0].get_yscale() == "log" and len(fig.axes[0].lines) == 2
    img = imread(p)
    assert img.shape[:2] == (420, 650) and _coloured(img).sum() > 200
    with pytest.raises(ValueError, match="equal length"):
        plot_curves({"bad": ([1, 2], [1])})
    with pytest.raises(ValueError, match="non-finite"):
        plot_curves({"bad": ([1, 2], [1, np.nan])})


def test_cumulative_error(tmp_path):
    p = tmp_path / "cum.png"
    e = np.array([0.0, 0.1, 0.1, 0.3])
    fig = plot_cumulative_error({"map": e}, p, max_error=0.4)
    x, y = fig.axes[0].lines[0].get_data()
    # fraction of errors ≤ ε: 1/4 at 0, 3/4 from 0.1, 1 from 0.3
    np.testing.assert_allclose(y[np.searchsorted(x, [0.0, 0.1, 0.2, 0.3, 0.4])],
                               [0.25, 0.75, 0.75, 1.0, 1.0])
    assert _ink(imread(p)) > 0.02
    with pytest.raises(ValueError, match="≥ 0"):
        plot_cumulative_error({"bad": [-1.0]})


def test_side_by_side_comparison(tmp_path):
    m = icosphere(2)
    flat = Mesh(m.vertices * [1, 1, 0.3], m.faces)
    p = tmp_path / "cmp.png"
    render_comparison([m, flat], p, labels=["before", "after"], size=(120, 120), dpi=100)
    img = imread(p)
    assert img.shape[:2] == (150, 240)                 # two panels + the label row
    left, right = img[30:, :120], img[30:, 120:]
    assert _ink(left) > 0.2 and _ink(right) > 0.05
    with pytest.raises(ValueError, match="labels"):
        render_comparison([m], labels=["a", "b"])


def test_map_transfer_picture(tmp_path):
    m = icosphere(2)
    n = m.n_vertices
    p = tmp_path / "map.png"
    render_map_transfer(m, m, PointMap.identity(n), p, size=(120, 120))
    img = imread(p)
    # the identity map: both panels show the same picture
    np.testing.assert_allclose(img[30:, :120], img[30:, 120:], atol=1e-6)
    perm = np.random.default_rng(0).permutation(n)     # any permutation is a valid map
    render_map_transfer(m, m, PointMap(perm, n), p, size=(120, 120))
    pushed = imread(p)
    assert np.abs(pushed[30:, :120] - pushed[30:, 120:]).max() > 0.2
    # a plain array keeps the old direction target → source for one release: the inverse
    # permutation as an array draws the same picture as the PointMap source → target
    inverse = np.argsort(perm)
    with pytest.warns(DeprecationWarning, match="target → source"):
        render_map_transfer(m, m, inverse, p, size=(120, 120))
    np.testing.assert_array_equal(imread(p), pushed)
    assert map_texture(m).shape == (n,)
    with pytest.raises(InputError, match="point_map"), pytest.warns(DeprecationWarning):
        render_map_transfer(m, m, np.zeros(3, int))
    with pytest.raises(InputError, match="per source vertex"):
        render_map_transfer(m, m, PointMap(np.zeros(3, int), n))
    with pytest.raises(InputError, match="goes to"):
        render_map_transfer(m, m, PointMap(np.zeros(n, int), n + 1))


def test_map_pictures_take_one_direction():
    """render_map and render_map_transfer read a PointMap the same way, source → target."""
    src, tgt = icosphere(1), icosphere(2)
    T = PointMap(np.arange(src.n_vertices) * 2 % tgt.n_vertices, tgt.n_vertices)
    f = np.arange(src.n_vertices, dtype=float)
    g = pushed_values(f, T, tgt)
    assert np.array_equal(g[T.indices], f)             # the mapped-onto vertices get f
    np.testing.assert_array_equal(transferred_colors(np.c_[f, f, f], T, tgt)[:, 0], g)
    with pytest.warns(DeprecationWarning, match="source_to_target"):
        transferred_colors(np.c_[f, f, f], target_mesh=tgt, source_to_target=T)
    assert render_map(src, tgt, T, size=(80, 80)) is not None
