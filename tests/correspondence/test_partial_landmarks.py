"""Geodesically consistent landmarks for partial matching: spectral matching on a planted
assignment problem, landmarks and their dense map on a generated shape cut in two."""

import numpy as np
import pytest
from scipy.spatial.distance import cdist

import specgeo as sg
from specgeo.correspondence import evaluation as ev
from specgeo.correspondence import landmarks
from specgeo.correspondence.landmarks import (
    consistent_landmarks,
    landmark_pointmap,
    spectral_matching,
)
from specgeo.correspondence.maps import PointMap, nearest_rows
from specgeo.correspondence.partial import (
    _probes,
    map_footprint,
    match_partial,
    partial_bases,
    submesh,
)
from specgeo.correspondence.sampling import farthest_point_samples
from specgeo.datasets import tube_poses
from specgeo.errors import PartialShapeError


def planted_problem(seed=0, n=30, decoys=4, noise=0.01):
    """n points in the unit square matched to a rotated, slightly noisy copy; each point has
    its true partner and ``decoys`` random ones as candidates. Affinities of assignment
    pairs from the agreement of their Euclidean distances (σ = 0.05)."""
    rng = np.random.default_rng(seed)
    p = rng.random((n, 2))
    c, s = np.cos(0.7), np.sin(0.7)
    q = p @ np.array([[c, -s], [s, c]]) + noise * rng.standard_normal((n, 2))
    first = np.repeat(np.arange(n), decoys + 1)
    second = np.concatenate([np.r_[i, rng.choice(np.delete(np.arange(n), i), decoys,
                                                  replace=False)] for i in range(n)])
    dp, dq = cdist(p, p)[np.ix_(first, first)], cdist(q, q)[np.ix_(second, second)]
    A = np.exp(-(dp - dq) ** 2 / (2 * 0.05 ** 2))
    A[first[:, None] == first[None, :]] = 0
    return A, first, second


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_spectral_matching_recovers_a_planted_assignment(seed):
    """With 4 random decoys per point (80 % wrong candidates), the principal eigenvector
    picks the planted partner of at least 29 of 30 points (measured: 30 of 30 for these
    seeds), one assignment per source and per target."""
    A, first, second = planted_problem(seed)
    chosen = spectral_matching(A, first, second)
    assert len(np.unique(first[chosen])) == len(chosen)
    assert len(np.unique(second[chosen])) == len(chosen)
    correct = np.count_nonzero(first[chosen] == second[chosen])
    assert correct >= 29
    # the descriptor-free baseline — each point's first listed decoy — is wrong everywhere
    assert np.count_nonzero(second[first == 0][1:] == 0) == 0


def test_spectral_matching_bad_input():
    with pytest.raises(ValueError, match="square"):
        spectral_matching(np.zeros((3, 2)), [0, 1, 2], [0, 1, 2])
    assert len(spectral_matching(np.zeros((0, 0)), [], [])) == 0


@pytest.fixture(scope="module")
def cut():
    """Pose 0 of the tube figure (1 322 vertices) cut at x = 2.5, matched into pose 1
    (near-isometric)."""
    poses = tube_poses(2, count=24)
    part, kept = submesh(poses[0], poses[0].vertices[:, 0] < 2.5)
    bp, bf, M, N, _ = partial_bases(part, poses[1], 40)
    return part, poses[1], kept, bp, bf, M, N


def test_landmarks_on_a_cut_shape_are_near_their_true_images(cut):
    """The landmarks of the cut tube figure lie within 0.05·√area of their true images
    (the identity): at least 90 % of them (measured: 5 of 5, at most 0.048), where the
    nearest descriptor neighbours of 50 samples are within 0.05 for 2 % only (the figure's
    tubes look alike). Their distance embedding maps the part at mean error < 0.05
    (measured 0.035) and its footprint covers the true region (IoU measured 0.97)."""
    part, full, kept, bp, bf, M, N = cut
    dm, dn = _probes(bp, bf, ENERGIES)
    L = consistent_landmarks(M, N, dm[:, :-1], dn[:, :-1])
    err = ev.geodesic_errors(full, PointMap(L.full, full.n_vertices),
                             PointMap(kept[L.part], full.n_vertices), geodesic="heat")
    assert np.mean(err < 0.05) >= 0.9
    X = farthest_point_samples(M.vertices, 50)
    nn = ev.geodesic_errors(full, PointMap(nearest_rows(dm[X, :-1], dn[:, :-1]), full.n_vertices),
                            PointMap(kept[X], full.n_vertices), geodesic="heat")
    assert np.mean(nn < 0.05) < 0.2
    assert L.part_distances.shape == (len(L.part), part.n_vertices)
    assert L.full_distances.shape == (len(L.part), full.n_vertices)
    T = landmark_pointmap(L)
    dense = ev.geodesic_errors(full, PointMap(T, full.n_vertices),
                               PointMap(kept, full.n_vertices), geodesic="heat")
    region = map_footprint(N, PointMap(T, full.n_vertices), 2 * M.mean_edge_length)
    truth = np.zeros(full.n_vertices, bool)
    truth[kept] = True
    assert dense.mean() < 0.05
    assert ev.region_iou(region, truth) > 0.8


def test_too_few_landmarks_is_a_partial_shape_error(cut):
    part, full, kept, bp, bf, M, N = cut
    dm, dn = _probes(bp, bf, 60)
    with pytest.raises(PartialShapeError, match="consistent"):
        consistent_landmarks(M, N, dm[:, :-1], dn[:, :-1], n_samples=3, min_landmarks=4)
    with pytest.raises(ValueError, match="tau"):
        landmark_pointmap(consistent_landmarks(M, N, dm[:, :-1], dn[:, :-1], n_samples=20,
                                               n_pool=200), tau=0.0)


#: the tube figure's tubes are nearly rotationally symmetric, so several landmark sets are
#: about equally consistent and which one wins depends on the descriptors: measured mean error
#: 0.035 with 60 WKS energies, 0.42 with 100 (a rotated solution); docs/correspondence.md
ENERGIES = 60


@pytest.fixture(scope="module")
def matched(cut):
    part, full, kept, *_ = cut
    return match_partial(part, full, 40, k_init=20, n_energies=ENERGIES)


def test_match_partial_from_landmarks_on_the_cut(cut, matched):
    """The default (landmarks, densified) maps the cut tube figure at mean error < 0.04
    (measured 0.019, 0.035 before densification; init="pfm" on the same pair: 0.349) with the
    region's IoU > 0.8; the first landmark hypothesis is kept, orientation-preserving."""
    part, full, kept, *_ = cut
    truth = PointMap(kept, full.n_vertices)
    err = ev.geodesic_errors(full, matched.pointmap, truth, geodesic="heat").mean()
    assert matched.info["init"] == "landmarks" and matched.info["landmarks"] >= 4
    assert matched.info["hypothesis"] == 0 and matched.info["orientation"] > 0.5
    assert matched.info["dense_landmarks"] > matched.info["landmarks"]
    assert err < 0.04
    region = np.zeros(full.n_vertices, bool)
    region[kept] = True
    assert ev.region_iou(matched.region, region) > 0.8
    assert matched.fmap.C.shape[1] == 40 and matched.rank >= 1


@pytest.mark.parametrize("factor", [1e-3, 1e4])
def test_match_partial_from_landmarks_is_scale_invariant(cut, matched, factor):
    """Everything runs on the shapes divided by √area(full): scaled copies give the same
    landmarks and the same map (≥ 99 % identical entries)."""
    part, full, *_ = cut
    scaled = match_partial(sg.Mesh(part.vertices * factor, part.faces),
                           sg.Mesh(full.vertices * factor, full.faces), 40, k_init=20,
                           n_energies=ENERGIES)
    assert scaled.info["landmarks"] == matched.info["landmarks"]
    assert np.mean(scaled.pointmap.indices == matched.pointmap.indices) >= 0.99
    assert np.mean(scaled.region == matched.region) >= 0.99


def test_match_partial_options_and_fallback(cut, monkeypatch):
    part, full, kept, *_ = cut
    with pytest.raises(ValueError, match="init"):
        match_partial(part, full, 40, k_init=20, init="nearest")
    refined = match_partial(part, full, 40, k_init=20, refine=True, n_energies=ENERGIES)
    err = ev.geodesic_errors(full, refined.pointmap, PointMap(kept, full.n_vertices),
                             geodesic="heat").mean()
    assert err < 0.06                                       # measured 0.028

    def none_found(*args, **kwargs):
        raise PartialShapeError("only 2 geodesically consistent matches")

    monkeypatch.setattr(landmarks, "landmark_hypotheses", none_found)
    fallback = match_partial(part, full, 20, k_init=10, n_energies=ENERGIES, iterations=1)
    assert fallback.info["init"] == "pfm" and len(fallback.info["energies"]) == 1
