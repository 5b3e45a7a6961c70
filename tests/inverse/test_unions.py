"""Spectral unions of partial shapes: Dirichlet–Neumann bracketing, scale, join."""

import numpy as np
import pytest

from specgeo import Mesh
from specgeo.datasets import tube_poses
from specgeo.errors import InputError, MeshError, SpectrumError
from specgeo.inverse import (cut_parts, fit_scale, geodesic_cells, join_parts, region_iou,
                             union_spectrum)
from specgeo.inverse.unions import _spectrum
from specgeo.operators import mass_matrix


def mirrored_ellipsoid(m=6, n=14):
    """An ellipsoid (semi-axes 1.5, 1, 0.8) whose lower half is the mirror image of its
    upper half in z = 0, the equator ring shared; faces labelled 0 (upper) and 1 (lower)."""
    phi = 2 * np.pi * np.arange(n) / n
    rings = [np.column_stack([1.5 * np.sin(t) * np.cos(phi), np.sin(t) * np.sin(phi),
                              np.full(n, 0.8 * np.cos(t))])
             for t in np.linspace(0, np.pi / 2, m + 1)[1:]]
    upper = np.vstack([[0.0, 0.0, 0.8], *rings])
    j = np.arange(n)
    faces = [np.column_stack([np.zeros(n, int), 1 + j, 1 + (j + 1) % n])]
    for i in range(m - 1):
        a, b = 1 + i * n + j, 1 + i * n + (j + 1) % n
        c, d = a + n, b + n
        faces += [np.column_stack([a, c, d]), np.column_stack([a, d, b])]
    faces = np.vstack(faces)
    nu = len(upper)
    mirror = np.where(np.arange(nu) >= nu - n, np.arange(nu), nu + np.arange(nu))
    vertices = np.vstack([upper, upper[: nu - n] * [1, 1, -1]])
    all_faces = np.vstack([faces, mirror[faces][:, ::-1]])
    return Mesh(vertices, all_faces), np.repeat([0, 1], len(faces))


@pytest.fixture(scope="module")
def tube():
    return tube_poses(3, count=16)


def test_whole_shape_is_its_own_union(tube):
    full = tube[1]
    u = union_spectrum([full], 20)
    np.testing.assert_allclose(u.eigenvalues[1:], _spectrum(full, 20, "neumann", "lumped")[1:],
                               rtol=1e-10)
    assert u.eigenvalues[0] == 0 and u.area == pytest.approx(full.area)


def test_mirror_halves_give_the_exact_spectrum():
    """Even eigenfunctions are Neumann on a half, odd ones Dirichlet: each counted once."""
    full, labels = mirrored_ellipsoid()
    halves = [m for m, _ in cut_parts(full, labels)]
    truth = _spectrum(full, 25, "neumann", "lumped")
    u = union_spectrum(halves, 25)
    np.testing.assert_allclose(u.eigenvalues[1:], truth[1:], rtol=1e-8)
    # the baselines are far off: Weyl with the summed area, and one half alone
    assert np.mean(np.abs(u.weyl[1:] / truth[1:] - 1)) > 0.05
    assert np.mean(np.abs(_spectrum(halves[0], 25, "neumann", "lumped")[1:] / truth[1:] - 1)) > 0.3


@pytest.mark.parametrize("n_parts", [2, 3, 4])
def test_bracketing_and_accuracy_on_a_cut_tube(tube, n_parts):
    """Merged Neumann ≤ true ≤ merged Dirichlet (a theorem, also for the discretization);
    measured mean relative error of the estimate 0.046, 0.22, 0.13 for 2, 3, 4 parts (the
    largest part's spectrum: > 0.8); the bound 0.3 leaves room for solver and platform."""
    full = tube[1]
    parts = [m for m, _ in cut_parts(full, geodesic_cells(full, n_parts))]
    truth = _spectrum(full, 20, "neumann", "lumped")
    u = union_spectrum(parts, 20)
    assert np.all(u.lower <= truth * (1 + 1e-9) + 1e-12)
    assert np.all(truth <= u.upper * (1 + 1e-9))
    assert u.area == pytest.approx(full.area, rel=1e-12)       # a tiling: areas add
    error = np.mean(np.abs(u.eigenvalues[1:] / truth[1:] - 1))
    largest = max(parts, key=lambda m: m.area)
    baseline = np.mean(np.abs(_spectrum(largest, 20, "neumann", "lumped")[1:] / truth[1:] - 1))
    assert error < 0.3 < baseline


def test_fit_scale_recovers_units(tube):
    lam = _spectrum(tube[1], 15, "neumann", "lumped")
    assert fit_scale(lam, lam / 1e6) == pytest.approx(1e3, rel=1e-12)   # λ(sX) = λ/s²
    with pytest.raises(SpectrumError):
        fit_scale(np.zeros(5), lam)


def test_cuts_tile_the_shape(tube):
    full = tube[0]
    labels = geodesic_cells(full, 3)
    assert set(np.unique(labels)) == {0, 1, 2}
    cut = cut_parts(full, labels)
    assert sum(m.area for m, _ in cut) == pytest.approx(full.area, rel=1e-12)
    for m, used in cut:                          # vertex i of the part is vertex used[i]
        np.testing.assert_array_equal(m.vertices, full.vertices[used])


def test_bad_input(tube):
    full = tube[0]
    with pytest.raises(InputError):
        union_spectrum([], 10)
    with pytest.raises(InputError):
        union_spectrum([full.vertices], 10)
    with pytest.raises(InputError):
        union_spectrum([full], 1)
    with pytest.raises(InputError):
        cut_parts(full, np.zeros(full.n_faces - 1, int))
    with pytest.raises(InputError):
        cut_parts(full, np.full(full.n_faces, -1))
    with pytest.raises(MeshError):
        cut_parts(full, np.where(np.arange(full.n_faces) < 5, 0, 2))    # label 1 empty
    with pytest.raises(InputError):
        geodesic_cells(full, 0)
    with pytest.raises(InputError):
        join_parts(full, [full], method="magic")


@pytest.mark.parametrize("scale", [1e-3, 1e4])
def test_union_spectrum_follows_the_units(tube, scale):
    """λ(sX) = λ(X)/s² for the estimate and both bounds (the same merge order)."""
    parts = [m for m, _ in cut_parts(tube[1], geodesic_cells(tube[1], 3))]
    u = union_spectrum(parts, 15)
    v = union_spectrum([Mesh(m.vertices * scale, m.faces) for m in parts], 15)
    for a, b in ((u.eigenvalues, v.eigenvalues), (u.lower, v.lower), (u.upper, v.upper)):
        np.testing.assert_allclose(b * scale ** 2, a, rtol=1e-7, atol=1e-9 * a[-1])
    assert v.area == pytest.approx(u.area * scale ** 2, rel=1e-12)


def test_join_localizes_parts_on_a_template_in_other_units(tube):
    """Parts of one pose, template = another pose in millimetres: the union spectrum brings
    the template to the parts' units, Hamiltonian localization places each part.
    Measured (2 parts, the light settings below): scale 0.979e-3 (the poses differ), IoU
    0.923 and 0.918, joined 0.929 and 0.842 (the defaults: 0.923, 0.904; 0.960, 0.914);
    the threshold 0.75 is 0.09 below the worst."""
    torch = pytest.importorskip("torch")
    torch.manual_seed(0)
    full = tube[1]
    template = Mesh(tube[2].vertices * 1000.0, tube[2].faces)
    cut = cut_parts(full, geodesic_cells(full, 2))
    joined = join_parts(template, [m for m, _ in cut], k=12, steps=25, n_balls=12, modes=8)
    assert joined.scale == pytest.approx(1e-3, rel=0.05)
    b = mass_matrix(joined.template, "lumped").diagonal()
    for i, (_, used) in enumerate(cut):
        truth = np.zeros(full.n_vertices, bool)
        truth[used] = True
        assert region_iou(joined.memberships[i], truth, b) > 0.75
        assert region_iou(joined.regions[i], truth, b) > 0.75
    assert not (joined.regions.sum(axis=0) > 1).any()              # joined parts are disjoint
