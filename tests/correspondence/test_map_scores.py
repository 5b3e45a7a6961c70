"""The ground-truth-free score of partial maps (geodesic distortion), the
orientation agreement of landmark triplets, the landmark hypotheses they choose from and
the densification of landmarks, on the generated tube figure cut in two (the fixture of
test_partial_landmarks)."""

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from specgeo import Mesh
from specgeo.correspondence.landmarks import (
    Landmarks,
    consistent_landmarks,
    densify_landmarks,
    landmark_hypotheses,
    landmark_pointmap,
)
from specgeo.correspondence.map_scores import geodesic_distortion
from specgeo.correspondence.orientation import landmark_orientation
from specgeo.correspondence.partial import _probes, partial_bases, submesh
from specgeo.correspondence.registration import edge_graph
from specgeo.correspondence.sampling import farthest_point_samples
from specgeo.datasets import tube_poses
from specgeo.errors import InputError


@pytest.fixture(scope="module")
def cut():
    """Pose 0 of the tube figure cut at x = 2.5, and pose 1 (near-isometric), both scaled
    to area(full) = 1 as match_partial does."""
    poses = tube_poses(2, count=24)
    part, kept = submesh(poses[0], poses[0].vertices[:, 0] < 2.5)
    bp, bf, M, N, _ = partial_bases(part, poses[1], 40)
    return M, N, kept, bp, bf


def true_landmarks(M, N, kept, count=12):
    """Farthest-point samples of the part matched to their true images, with their
    edge-graph distance fields."""
    x = farthest_point_samples(M.vertices, count)
    y = kept[x]
    return Landmarks(x, y, dijkstra(edge_graph(M), indices=x), dijkstra(edge_graph(N), indices=y),
                     np.zeros(count))


def test_geodesic_distortion_known_values(cut):
    """0 for the identity of a shape (every distance kept), exactly 1 for a constant map
    (every image distance 0); the true part → full map of the near-isometric cut pair is
    far below a map shifted along the figure (measured 0.007 and 0.43)."""
    M, N, kept, *_ = cut
    assert geodesic_distortion(N, N, np.arange(N.n_vertices)) == 0.0
    assert geodesic_distortion(M, N, np.zeros(M.n_vertices, int)) == pytest.approx(1.0)
    true = geodesic_distortion(M, N, kept)
    shifted = geodesic_distortion(M, N, np.roll(kept, M.n_vertices // 3))
    assert true < 0.05 and shifted > 5 * true
    # two disjoint copies of the full shape: part samples sent to both are infinitely apart
    twice = Mesh(np.vstack([N.vertices, N.vertices + 10.0]), np.vstack([N.faces, N.faces + N.n_vertices]))
    split = np.where(np.arange(M.n_vertices) % 2 == 0, kept, kept + N.n_vertices)
    assert geodesic_distortion(M, twice, split) == np.inf
    assert geodesic_distortion(M, twice, kept) == pytest.approx(geodesic_distortion(M, N, kept))
    with pytest.raises(InputError, match="one full-shape vertex"):
        geodesic_distortion(M, N, kept[:-1])
    with pytest.raises(InputError, match="two samples"):
        geodesic_distortion(M, N, kept, samples=[0])


def test_landmark_orientation_of_direct_and_reversed_matches(cut):
    """True landmarks of the cut pair turn the same way on both shapes (agreement > 0.9;
    measured 1.0); reversing the full shape's faces (its orientation) negates the agreement
    exactly, and reflecting its coordinates with the faces kept leaves it unchanged (the
    orientation is that of the faces' cyclic order)."""
    M, N, kept, *_ = cut
    L = true_landmarks(M, N, kept)
    direct = landmark_orientation(M, N, L)
    assert direct > 0.9
    assert landmark_orientation(M, Mesh(N.vertices, N.faces[:, ::-1]), L) == -direct
    mirrored = Mesh(N.vertices * np.array([-1.0, 1.0, 1.0]), N.faces)
    assert landmark_orientation(M, mirrored, L) == pytest.approx(direct)
    with pytest.raises(InputError, match="one row per landmark"):
        landmark_orientation(N, M, L)


def test_landmark_hypotheses_are_disjoint_and_start_with_the_spectral_solution(cut):
    """The first hypothesis is consistent_landmarks' set; every later one keeps its
    full-shape landmarks at least ``suppression`` away from those of the earlier ones."""
    M, N, kept, bp, bf = cut
    dm, dn = _probes(bp, bf, 60)
    sets = landmark_hypotheses(M, N, dm[:, :-1], dn[:, :-1], n_hypotheses=3, suppression=0.1)
    first = consistent_landmarks(M, N, dm[:, :-1], dn[:, :-1])
    assert np.array_equal(sets[0].part, first.part) and np.array_equal(sets[0].full, first.full)
    assert 1 <= len(sets) <= 3
    for h in range(1, len(sets)):
        earlier = np.vstack([s.full_distances for s in sets[:h]])
        assert earlier[:, sets[h].full].min() >= 0.1
    with pytest.raises(InputError, match="n_hypotheses"):
        landmark_hypotheses(M, N, dm[:, :-1], dn[:, :-1], n_hypotheses=0)


def test_densify_landmarks_adds_the_maps_images(cut):
    """Densification keeps the old landmarks first and adds farthest-point samples of the
    part matched by the given map, with their edge-graph distance fields; from the true map
    the densified distance embedding maps the cut pair closer to the truth than the
    spectral-matching landmarks alone (measured mean edge-graph error 0.040 → 0.0002, in
    √area units)."""
    M, N, kept, bp, bf = cut
    dm, dn = _probes(bp, bf, 60)
    first = consistent_landmarks(M, N, dm[:, :-1], dn[:, :-1])
    dense = densify_landmarks(M, N, first, kept, count=30)
    L = len(first.part)
    assert np.array_equal(dense.part[:L], first.part) and np.array_equal(dense.full[:L], first.full)
    assert len(dense.part) > L and np.array_equal(dense.full[L:], kept[dense.part[L:]])
    assert len(np.unique(dense.part)) == len(dense.part)
    assert np.allclose(dense.full_distances[L:], dijkstra(edge_graph(N), indices=dense.full[L:]))
    assert dense.part_distances.shape == (len(dense.part), M.n_vertices)

    def error(landmarks):
        T = landmark_pointmap(landmarks)
        d = dijkstra(edge_graph(N), indices=np.unique(kept))
        row = np.searchsorted(np.unique(kept), kept)
        return d[row, T].mean()

    assert error(dense) < 0.5 * error(first)
    with pytest.raises(InputError, match="one image per part vertex"):
        densify_landmarks(M, N, first, kept[:-1], count=30)
