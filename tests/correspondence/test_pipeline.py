"""The matching pipeline on generated shapes with known correspondence, and its evaluation."""

import numpy as np
import pytest

import specgeo as sg
from specgeo.correspondence import PointMap
from specgeo.correspondence import evaluation as ev
from specgeo.correspondence.pipeline import match
from specgeo.datasets import rigid_motion, tube_poses


@pytest.fixture(scope="module")
def tubes():
    poses = tube_poses(3, count=20)
    bases = [sg.eigenbasis(sg.cotan_laplacian(m), 50) for m in poses]
    return poses, bases


def test_zoomout_recovers_an_exact_isometry(tubes):
    """Rigid motion + vertex permutation: exactly isometric, truth = the permutation."""
    poses, bases = tubes
    X = poses[0]
    perm = np.random.default_rng(0).permutation(X.n_vertices)   # Y vertex j = X vertex perm[j]
    Y = rigid_motion(sg.Mesh(X.vertices[perm], np.argsort(perm)[X.faces]), seed=1)
    by = sg.eigenbasis(sg.cotan_laplacian(Y), 50)
    truth = PointMap(np.argsort(perm), Y.n_vertices)            # X vertex i ↦ its index in Y
    r = match(bases[0], by, method="zoomout", k=50, k_init=12)
    err = ev.geodesic_errors(Y, r.pointmap, truth, np.arange(0, X.n_vertices, 7))
    assert err.mean() < 0.01                                    # the requirement
    assert ev.hit_rate(err) == 1.0


def test_methods_rank_as_expected_on_a_bent_pose(tubes):
    """Near-isometric pose (bent joints): refinement improves on descriptors alone, and
    every method beats a random map by far (random: mean error ≈ 0.6)."""
    poses, bases = tubes
    truth = PointMap.identity(poses[0].n_vertices)
    x = np.arange(0, poses[0].n_vertices, 5)
    mean = {}
    for method in ("wks", "fmap", "zoomout"):
        r = match(bases[0], bases[1], method=method, k=50, k_init=12)
        mean[method] = ev.geodesic_errors(poses[1], r.pointmap, truth, x, geodesic="heat").mean()
    assert mean["zoomout"] < 0.03
    assert mean["zoomout"] < mean["fmap"] and mean["zoomout"] < mean["wks"]
    assert max(mean.values()) < 0.2


def test_cmc_and_ranks_against_a_brute_force_count():
    rng = np.random.default_rng(2)
    fx, fy = rng.random((40, 3)), rng.random((50, 3))
    truth = PointMap(rng.integers(0, 50, 40), 50)
    ranks = ev.match_ranks(fx, fy, truth, chunk=7)
    d = np.linalg.norm(fx[:, None] - fy[None], axis=2)
    assert np.array_equal(ranks, [(d[i] < d[i, truth.indices[i]]).sum() for i in range(40)])
    assert ev.cmc(ranks, 50, fraction=0.02) == np.mean(ranks < 1)
    assert ev.cmc(np.zeros(5), 50) == 1.0


def test_geodesic_errors_know_the_distance_and_the_symmetry():
    sphere = sg.datasets.icosphere(3)
    n = sphere.n_vertices
    v = sphere.vertices
    antipode = np.argmin(np.linalg.norm(v[:, None] + v[None], axis=2), axis=1)
    truth, flipped = PointMap.identity(n), PointMap(antipode, n)
    err = ev.geodesic_errors(sphere, flipped, truth, [0, 1, 2])
    # antipodes are π apart on the unit sphere (polyhedral: within 1 %); area → 4π
    assert np.allclose(err, np.pi / np.sqrt(sphere.face_areas.sum()), rtol=0.01)
    assert np.allclose(ev.geodesic_errors(sphere, flipped, truth, [0, 1, 2],
                                          symmetry=flipped), 0)
    th, curve = ev.cumulative_curve([0.0, 0.1, 0.3])
    assert curve[0] == pytest.approx(1 / 3) and curve[-1] == pytest.approx(2 / 3)


def test_eigenfunction_errors_and_map_quality(tubes):
    poses, bases = tubes
    ident = PointMap.identity(poses[0].n_vertices)
    e = ev.eigenfunction_errors(bases[0], bases[0], ident, 10)
    assert np.allclose(e, 0)
    assert ev.coverage(ident) == 1 and ev.bijectivity(ident, ident) == 1
    assert ev.edge_stretch(poses[0], poses[0], ident) == pytest.approx(1.0)
    collapse = PointMap(np.zeros(poses[0].n_vertices, np.int64), poses[0].n_vertices)
    assert ev.coverage(collapse) == 1 / poses[0].n_vertices


def test_bad_input(tubes):
    poses, bases = tubes
    with pytest.raises(ValueError, match="k = 500"):
        match(bases[0], bases[1], method="zoomout", k=500)
    with pytest.raises(ValueError, match="landmark"):
        match(bases[0], bases[1], method="hkc", landmarks=[[0, 10 ** 6], [1, 1], [2, 2]])
    with pytest.raises(ValueError, match="method"):
        match(bases[0], bases[1], method="magic")
