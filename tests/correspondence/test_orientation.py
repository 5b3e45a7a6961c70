"""Orientation operators (Ren et al. 2018): pyFM's discretization as the oracle, the exact
sign flip under a reflection, and the orientation-aware functional map telling a shape
from its mirror image."""

import numpy as np
import pytest

import specgeo as sg
from specgeo.correspondence import PointMap, fit_functional_map
from specgeo.correspondence.orientation import face_gradients, orientation_operators
from specgeo.datasets import icosphere


def bumpy_sphere(subdiv=3):
    v = icosphere(subdiv).vertices
    x, y, z = v.T
    r = 1 + 0.15 * x * y + 0.2 * z * z * x + 0.1 * y ** 3 + 0.12 * z + 0.1 * x * z
    return sg.Mesh(v * r[:, None], icosphere(subdiv).faces)


def mirrored(mesh):
    """x → −x with reversed faces (normals stay outward): the same vertex i is the mirror
    image of vertex i."""
    return sg.Mesh(mesh.vertices * [-1.0, 1.0, 1.0], mesh.faces[:, ::-1])


def test_gradients_and_operators_match_pyfm():
    TriMesh = pytest.importorskip("pyFM.mesh").TriMesh
    from pyFM.mesh.geometry import get_orientation_op

    m = bumpy_sphere(2)
    rng = np.random.default_rng(0)
    f, phi = rng.standard_normal((m.n_vertices, 3)), rng.standard_normal((m.n_vertices, 6))
    tm = TriMesh(m.vertices, m.faces)
    ours = orientation_operators(m, phi, f)
    for j in range(3):
        g = tm.gradient(f[:, j])
        assert np.allclose(face_gradients(m, f[:, j])[:, :, 0], g, atol=1e-12 * np.abs(g).max())
        op = get_orientation_op(g, m.vertices, m.faces, tm.face_normals, tm.vertex_areas)
        ref = phi.T @ (tm.vertex_areas[:, None] * (op @ phi))     # Φᵀ B O_f Φ, lumped B
        assert np.allclose(ours[j], ref, atol=1e-12 * np.abs(ref).max())


def test_operator_is_skew_and_flips_under_a_reflection():
    m = bumpy_sphere(3)
    b = sg.eigenbasis(sg.cotan_laplacian(m), 12)
    d = b.eigenvectors[:, 1:4] ** 2
    O = orientation_operators(m, b.eigenvectors, d)
    # ∫ h ⟨n, ∇f × ∇g⟩ = −∫ g ⟨n, ∇f × ∇h⟩ on a closed surface (div(n × ∇f) = 0): skew up to
    # the discretization (face-averaged test functions), a few % on 642 vertices
    for o in O:
        assert np.linalg.norm(o + o.T) < 0.05 * np.linalg.norm(o)
    # the mirror image with outward normals: exactly −O for the same vertex functions
    assert np.allclose(orientation_operators(mirrored(m), b.eigenvectors, d), -O, atol=1e-13)
    # units: the operator of a scaled copy with the unit-area basis is the same
    s = sg.Mesh(1e3 * m.vertices, m.faces)
    assert np.allclose(orientation_operators(s, b.eigenvectors, d), O, rtol=1e-9, atol=1e-12)


def test_orientation_term_separates_a_shape_from_its_mirror():
    """A bumpy sphere and its mirror: the identity is orientation-reversing, so the
    orientation-preserving fit must not find it, the reversing fit must (intrinsic terms
    alone cannot tell the two apart: their energies are equal for both maps)."""
    X = bumpy_sphere(3)
    Y = mirrored(X)
    bx = sg.eigenbasis(sg.cotan_laplacian(X), 30)
    by = sg.eigenbasis(sg.cotan_laplacian(Y), 30)
    from specgeo.descriptors import wks
    dx, dy = wks(bx, n_energies=40), wks(by, n_energies=40)
    ident = PointMap.identity(X.n_vertices)
    hits = {}
    for mode in ("preserving", "reversing"):
        C = fit_functional_map(by, bx, dy, dx, k=15, commutativity_weight=1.0,
                               orientation_weight=1.0, source_mesh=Y, target_mesh=X,
                               orientation=mode)
        hits[mode] = np.mean(C.to_pointmap(by, bx).indices == ident.indices)
    assert hits["reversing"] > 0.9 and hits["preserving"] < 0.05, hits


def test_intrinsic_symmetry_of_a_mirror_symmetric_figure():
    """The tube figure is symmetric under z → −z: the orientation-reversing functional map
    must find that map (the extrinsic mirror + nearest neighbour is the reference), not the
    identity that every intrinsic term prefers equally."""
    from scipy.spatial import cKDTree

    from specgeo.correspondence import evaluation as ev
    from specgeo.correspondence.symmetry import reflection_symmetry
    from specgeo.datasets import tube_poses

    m = tube_poses(1, count=16)[0]
    mirror = cKDTree(m.vertices).query(m.vertices * [1.0, 1.0, -1.0])[1]
    S = reflection_symmetry(m, sg.eigenbasis(sg.cotan_laplacian(m), 40))
    x = np.arange(0, m.n_vertices, 4)
    err = ev.geodesic_errors(m, S, PointMap(mirror, m.n_vertices), x, geodesic="heat")
    assert err.mean() < 0.03
    assert np.mean(S.indices == np.arange(m.n_vertices)) < 0.1


def test_degenerate_faces_add_nothing():
    """A zero-area face (on a copy of one of its vertices) contributes 0, as its gradients
    do, although the values of f differ along its edges."""
    m = bumpy_sphere(2)
    a, b = m.faces[0, :2]
    v = np.vstack([m.vertices, m.vertices[a]])
    degenerate = sg.Mesh(v, np.vstack([m.faces, [a, m.n_vertices, b]]))
    rng = np.random.default_rng(1)
    f, phi = rng.standard_normal((len(v), 4)), rng.standard_normal((len(v), 7))
    ref = orientation_operators(m, phi[:-1], f[:-1])
    assert np.allclose(orientation_operators(degenerate, phi, f), ref, rtol=0,
                       atol=1e-14 * np.abs(ref).max())
