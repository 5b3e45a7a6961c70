"""Scale invariance of every matching step: the same point maps for a pair of shapes and for
its copies scaled by 1e-3 and 1e4 (areas × 1e-6 and × 1e8), and nearly the same for a
remeshed copy."""

import numpy as np
import pytest

import specgeo as sg
from specgeo.correspondence import PointMap, fit_functional_map
from specgeo.correspondence import evaluation as ev
from specgeo.correspondence.pipeline import match
from specgeo.correspondence.scale import unit_area
from specgeo.datasets import tube_poses


def scaled(mesh, s):
    return sg.Mesh(s * mesh.vertices, mesh.faces)


@pytest.fixture(scope="module")
def pair():
    X, Y = tube_poses(2, count=16)                       # 594 vertices, identity truth
    return X, Y


@pytest.fixture(scope="module")
def maps(pair):
    X, Y = pair
    out = {}
    for s in (1.0, 1e-3, 1e4):
        Xs, Ys = scaled(X, s), scaled(Y, s)
        bx, by = (sg.eigenbasis(sg.cotan_laplacian(m), 40) for m in (Xs, Ys))
        for method in ("wks", "fmap", "icp", "zoomout"):
            r = match(bx, by, method=method, k=40, source_mesh=Xs, target_mesh=Ys)
            out[s, method] = r.pointmap
        # the same pipeline from the hkc landmarks
        lm = np.array([[0, 0], [100, 100], [300, 300], [500, 500]])
        out[s, "hkc"] = match(bx, by, method="hkc", k=40, landmarks=lm).pointmap
    return out


@pytest.mark.parametrize("method", ["wks", "fmap", "icp", "zoomout", "hkc"])
@pytest.mark.parametrize("s", [1e-3, 1e4])
def test_scaled_copies_give_identical_maps(maps, pair, method, s):
    assert maps[s, method] == maps[1.0, method]
    if method == "zoomout":     # and the map is a good one, not a constant
        X, Y = pair
        err = ev.geodesic_errors(Y, maps[1.0, method], PointMap.identity(X.n_vertices),
                                 np.arange(0, X.n_vertices, 6), geodesic="heat")
        assert err.mean() < 0.03


def test_unit_area_basis_is_the_basis_of_the_rescaled_surface(pair):
    X, _ = pair
    b = sg.eigenbasis(sg.cotan_laplacian(scaled(X, 37.0)), 12)
    ref = sg.eigenbasis(sg.cotan_laplacian(scaled(X, 1 / np.sqrt(X.area))), 12)
    u = unit_area(b)
    assert u.info["area"] == pytest.approx(37.0 ** 2 * X.area, rel=1e-12)
    assert float(u.mass.sum()) == pytest.approx(1.0, rel=1e-12)
    assert np.allclose(u.eigenvalues, ref.eigenvalues, rtol=1e-8, atol=1e-10)
    assert np.allclose(np.abs(u.eigenvectors), np.abs(ref.eigenvectors), atol=1e-6)
    assert u.orthonormality_error() < 1e-10


def test_functional_map_carries_the_area_factor(pair):
    """Fitted between a shape and its copy × 10: C (in the given bases) is √(A_Y/A_X) = 10
    times the map between equal copies."""
    X, _ = pair
    b1 = sg.eigenbasis(sg.cotan_laplacian(X), 20)
    b10 = sg.eigenbasis(sg.cotan_laplacian(scaled(X, 10.0)), 20)
    from specgeo.descriptors import wks
    d = wks(b1, n_energies=30)
    C1 = fit_functional_map(b1, b1, d, d, k=10, commutativity_weight=1.0).C
    C10 = fit_functional_map(b1, b10, d, d, k=10, commutativity_weight=1.0).C
    # the eigenvectors of the copy may differ in sign: compare magnitudes
    assert np.allclose(np.abs(C10), 10 * np.abs(C1), rtol=1e-5, atol=1e-6)


def test_remeshed_copy_gives_nearly_the_same_map(pair, maps):
    """The target subdivided at edge midpoints (4× the faces, the same surface; its first n
    vertices are the original ones, so the truth stays the identity), at another scale:
    the map lands within a few edge lengths of the original map's points."""
    import trimesh

    X, Y = pair
    v, f = trimesh.remesh.subdivide(Y.vertices, Y.faces)
    Ysub = sg.Mesh(1e3 * v, f)
    assert np.allclose(Ysub.vertices[:Y.n_vertices], 1e3 * Y.vertices)
    bx = sg.eigenbasis(sg.cotan_laplacian(X), 50)
    bs = sg.eigenbasis(sg.cotan_laplacian(Ysub), 50)
    T = match(bx, bs, method="zoomout", k=50, source_mesh=X, target_mesh=Ysub).pointmap
    x = np.arange(0, X.n_vertices, 6)
    err = ev.geodesic_errors(Ysub, T, PointMap(np.arange(X.n_vertices), Ysub.n_vertices), x,
                             geodesic="heat")
    assert err.mean() < 0.03
    # distance to where the map on the original triangulation sends each vertex
    moved = np.linalg.norm(Ysub.vertices[T.indices] / 1e3 - Y.vertices[maps[1.0, "zoomout"].indices],
                           axis=1)
    assert np.median(moved) < 2 * Y.mean_edge_length
