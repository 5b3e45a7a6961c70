"""Intrinsic Delaunay triangulations (Fisher et al. 2007) against exact oracles: planar point
sets (where the intrinsic Delaunay triangulation is scipy's Delaunay triangulation), already
Delaunay meshes (unchanged), and the invariants of a flip (area, unflipped lengths, boundary)."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.spatial import Delaunay

from _checks import data
from _meshes import irregular_patch
from specgeo.datasets import flat_torus, icosphere
from specgeo.errors import MeshError, SpecgeoWarning
from specgeo.mesh import Mesh, intrinsic_delaunay, read_mesh
from specgeo.mesh.intrinsic import DELAUNAY_TOL, delaunay_double
from specgeo.operators import cotan_laplacian, cotan_stiffness


def edge_set(faces):
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    return {tuple(x) for x in e.tolist()}


def edge_lengths(mesh):
    """{(i, j): length} of every edge of ``mesh`` (from its metric)."""
    f, sq = mesh.faces, mesh.squared_edge_lengths
    out = {}
    for k in range(3):
        i, j = f[:, (k + 1) % 3], f[:, (k + 2) % 3]
        for a, b, l2 in zip(np.minimum(i, j), np.maximum(i, j), sq[:, k]):
            out[(int(a), int(b))] = float(np.sqrt(l2))
    return out


def planar_random_flips(points, faces, n_flips, seed):
    """A non-Delaunay triangulation of the same points: random flips of convex quads."""
    rng = np.random.default_rng(seed)
    faces = [list(f) for f in faces]
    def cross(a, b, c):
        (x1, y1), (x2, y2) = points[b] - points[a], points[c] - points[a]
        return x1 * y2 - y1 * x2

    for _ in range(n_flips):
        opp = {}
        for fi, f in enumerate(faces):
            for k in range(3):
                opp.setdefault(frozenset((f[(k + 1) % 3], f[(k + 2) % 3])), []).append((fi, k))
        interior = [v for v in opp.values() if len(v) == 2]
        (f, k), (g, j) = interior[rng.integers(len(interior))]
        a, b, c = faces[f][k], faces[f][(k + 1) % 3], faces[f][(k + 2) % 3]
        d = faces[g][j]
        if cross(a, b, d) > 1e-9 and cross(d, c, a) > 1e-9:   # convex quad: flip bc → ad
            faces[f], faces[g] = [a, b, d], [d, c, a]
    return np.array(faces)


@pytest.fixture(scope="module")
def planar():
    rng = np.random.default_rng(3)
    p = rng.random((150, 2))
    tri = Delaunay(p).simplices
    (x1, y1), (x2, y2) = (p[tri[:, 1]] - p[tri[:, 0]]).T, (p[tri[:, 2]] - p[tri[:, 0]]).T
    signed = x1 * y2 - y1 * x2
    tri[signed < 0] = tri[signed < 0][:, [0, 2, 1]]
    return p, tri, planar_random_flips(p, tri, 400, seed=1)


def test_planar_points_give_back_the_delaunay_triangulation(planar):
    """Flat metric of a convex point set: the intrinsic Delaunay triangulation of any
    triangulation of the points is their (unique, generic points) Delaunay triangulation."""
    p, tri, bad = planar
    assert edge_set(bad) != edge_set(tri)
    idt = intrinsic_delaunay(Mesh(p, bad), mollify_factor=0.0)
    assert edge_set(idt.faces) == edge_set(tri)
    # every length is the Euclidean distance of its endpoints (flips lay out the plane;
    # mollification, off here, would lengthen all edges of these slivers by ~1e-7)
    for (i, j), l in edge_lengths(idt).items():
        assert l == pytest.approx(np.linalg.norm(p[i] - p[j]), rel=1e-12)


def test_invariants_of_the_flips(planar):
    """Area, boundary, the lengths of unflipped edges are preserved; all cotangent weights
    of interior edges become non-negative (the Delaunay condition cot α + cot β ≥ 0)."""
    p, _, bad = planar
    mesh = Mesh(p, bad)
    idt = intrinsic_delaunay(mesh, mollify_factor=0.0)
    assert idt.area == pytest.approx(mesh.area, rel=1e-13)
    np.testing.assert_array_equal(idt.boundary_vertices, mesh.boundary_vertices)
    assert {tuple(sorted(e)) for e in idt.boundary_edges.tolist()} == \
        {tuple(sorted(e)) for e in mesh.boundary_edges.tolist()}
    before, after = edge_lengths(mesh), edge_lengths(idt)
    kept = set(before) & set(after)
    assert kept and all(after[e] == pytest.approx(before[e], rel=1e-14) for e in kept)
    boundary = {tuple(sorted(e)) for e in mesh.boundary_edges.tolist()}

    def interior_weights(m):      # −L_ij = (cot α + cot β)/2 of the interior edges
        L = cotan_stiffness(m).tocoo()
        return np.array([-w for i, j, w in zip(L.row, L.col, L.data)
                         if i < j and (i, j) not in boundary])
    assert interior_weights(idt).min() >= -DELAUNAY_TOL
    assert interior_weights(mesh).min() < -1.0


def test_delaunay_mesh_is_unchanged():
    """An icosphere (acute triangles) is already Delaunay: no flip, the same lengths."""
    mesh = icosphere(3)
    idt = intrinsic_delaunay(mesh)
    np.testing.assert_array_equal(idt.faces, mesh.faces)
    np.testing.assert_allclose(idt.face_lengths**2, mesh.squared_edge_lengths, rtol=1e-14)
    torus = flat_torus(1.0, 1.0, 10)          # intrinsic input (face_lengths only)
    np.testing.assert_allclose(intrinsic_delaunay(torus).face_lengths, torus.face_lengths)


def test_real_remesh_becomes_delaunay_and_keeps_the_surface():
    """camel-gallop-03 (14 % negative cotangent weights): after the flips the cotangent
    Laplacian keeps its area and every weight but those of edges a flip cannot fix without
    duplicating an edge (degree-3 vertices; measured: 1 of 15 000) is non-negative."""
    mesh = read_mesh(data("camel_gallop/camel-gallop-03.off"))
    with pytest.warns(SpecgeoWarning, match="1 interior edge"):
        idt = intrinsic_delaunay(mesh)
    assert idt.area == pytest.approx(mesh.area, rel=1e-12)
    L = cotan_stiffness(idt).tocoo()
    positive = (L.row != L.col) & (L.data > DELAUNAY_TOL * abs(L.data).max())
    assert positive.sum() <= 2
    L0 = cotan_stiffness(mesh).tocoo()
    assert ((L0.row != L0.col) & (L0.data > 0)).sum() > 1000


def test_non_manifold_and_degenerate_input():
    """A non-manifold edge (three faces) is kept and the rest flips; a zero-area face is
    mollified (Sharp & Crane 2020) so every triangle satisfies the triangle inequality."""
    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.05, 0], [0.5, -0.05, 0], [0.5, 0, 1.0]])
    fan = Mesh(v, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])          # edge 01 in three faces
    np.testing.assert_array_equal(intrinsic_delaunay(fan).faces, fan.faces)
    flat = Mesh([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]], [[0, 1, 3], [1, 2, 3], [0, 2, 1]])
    idt = intrinsic_delaunay(flat)
    l = idt.face_lengths
    slack = l[:, [1, 2, 0]] + l[:, [2, 0, 1]] - l
    assert slack.min() >= 1e-5 * flat.mean_edge_length * (1 - 1e-9)
    assert (idt.face_areas > 0).all()


def test_metric_errors():
    sphere = icosphere(1)
    with pytest.raises(MeshError, match="zero length"):
        intrinsic_delaunay(Mesh(np.zeros_like(sphere.vertices), sphere.faces))
    with pytest.raises(MeshError, match="overflow"):
        intrinsic_delaunay(Mesh(sphere.vertices * 1e200, sphere.faces))
    with pytest.raises(MeshError, match="underflow"):
        cotan_laplacian(Mesh(sphere.vertices * 1e-200, sphere.faces))
    with pytest.raises(ValueError, match="mollify"):
        intrinsic_delaunay(sphere, mollify_factor=-1)


def test_intrinsic_operator_option():
    """cotan_laplacian(…, intrinsic=True) is the operator of the flipped mesh, recorded in
    its parameters (and so in cache keys)."""
    p = np.random.default_rng(0).random((60, 2))
    tri = Delaunay(p).simplices
    bad = planar_random_flips(p, tri, 100, seed=2)
    op = cotan_laplacian(Mesh(p, bad), intrinsic=True)
    ref = cotan_laplacian(intrinsic_delaunay(Mesh(p, bad)))
    assert abs(op.stiffness - ref.stiffness).max() == 0 and op.params == {"intrinsic": True}
    assert op.fingerprint() != cotan_laplacian(Mesh(p, bad)).fingerprint()


def embedded_random_flips(mesh, fraction, seed=0):
    """Flip a random ``fraction`` of the edges of an embedded mesh (one flip per face, no
    duplicated edge): a non-Delaunay triangulation of nearly the same surface."""
    rng = np.random.default_rng(seed)
    f = np.array(mesh.faces)
    m = len(f)
    he = np.concatenate([f[:, [1, 2]], f[:, [2, 0]], f[:, [0, 1]]])
    twin = {(a, b): s for s, (a, b) in enumerate(he.tolist())}
    edges = {frozenset(e) for e in he.tolist()}
    used = np.zeros(m, bool)
    for s in rng.permutation(len(he))[: int(fraction * len(he) / 2)]:
        t = twin.get((he[s, 1], he[s, 0]))
        fi, k = s % m, s // m
        if t is None or used[fi] or used[t % m]:
            continue
        gi, j = t % m, t // m
        a, d = f[fi, k], f[gi, j]
        if frozenset((a, d)) in edges:
            continue
        b, c = f[fi, (k + 1) % 3], f[fi, (k + 2) % 3]
        f[fi], f[gi] = [a, b, d], [d, c, a]
        edges.add(frozenset((a, d)))
        used[fi] = used[gi] = True
    return Mesh(mesh.vertices, f)


def test_intrinsic_operator_improves_the_spectrum_of_a_flipped_sphere():
    """Unit sphere, exact eigenvalues l(l+1): on an icosphere with 30 % random flips the
    cotangent eigenvalues (l ≤ 3) err twice as much as on the icosphere; on the intrinsic
    Delaunay triangulation of the flipped mesh they are as good as on the icosphere
    (measured at 2562 vertices: 1.91 % → 0.94 % against 0.97 %; benchmarks/
    intrinsic_spectrum.py)."""
    from specgeo.spectrum import eigenbasis

    exact = np.repeat([2.0, 6.0, 12.0], [3, 5, 7])
    sphere = icosphere(3)
    flipped = embedded_random_flips(sphere, 0.3)

    def error(mesh, intrinsic):
        op = cotan_laplacian(mesh, intrinsic=intrinsic)
        lam = eigenbasis(op, 16, method="dense").eigenvalues[1:]
        return np.mean(np.abs(lam - exact) / exact)
    plain, fixed, ref = error(flipped, False), error(flipped, True), error(sphere, False)
    assert plain > 1.5 * ref
    assert fixed < 1.1 * ref


def _folded_matrices(mesh):
    double, fold = delaunay_double(mesh)
    n = mesh.n_vertices
    op = cotan_laplacian(double, mass="lumped")
    copy = sp.csr_matrix((np.ones(2 * n), (np.arange(2 * n), fold)), shape=(2 * n, n))
    return 0.5 * (copy.T @ op.stiffness @ copy), 0.5 * (copy.T @ op.mass @ copy)


def test_double_region_grows_until_its_border_is_delaunay(monkeypatch):
    """With no ring around the edges to check, the first region's flips reach its border
    (measured on this patch: a 52-face region fails, the regrown 166-face one holds); the
    result is the same triangulation as with the default region (operators equal to
    rounding, measured 0)."""
    import specgeo.mesh.intrinsic as intrinsic

    mesh = irregular_patch(400)
    L_ref, M_ref = _folded_matrices(mesh)
    calls = []
    original = intrinsic._flip_double_region
    monkeypatch.setattr(intrinsic, "REGION_RINGS", 0)
    monkeypatch.setattr(intrinsic, "_flip_double_region",
                        lambda *a: calls.append(original(*a)) or calls[-1])
    L, M = _folded_matrices(mesh)
    assert len(calls) >= 2 and calls[0] is None and calls[-1] is not None
    assert abs(L - L_ref).max() <= 1e-12 * abs(L_ref).max()
    assert abs(M - M_ref).max() <= 1e-12 * abs(M_ref).max()


def test_double_flips_the_boundary_edges_and_is_the_tufted_laplacian():
    """A random-point patch whose boundary is the 4 corners of the square: its boundary
    edges face angles near π, which :func:`intrinsic_delaunay` cannot flip (weights < −1).
    On the double every edge is Delaunay (the folded weights are non-negative; the double's
    own vertex pairs mean nothing, its faces mix a vertex and its mirror copy), the double
    covers the area twice, and the folded operator ½ Pᵀ L P, ½ Pᵀ B P is robust_laplacian's
    tufted Laplacian and lumped mass (Sharp & Crane 2020) to rounding (measured 1e-14
    relative)."""
    robust_laplacian = pytest.importorskip("robust_laplacian")
    mesh = irregular_patch(400)
    L_flat = cotan_stiffness(intrinsic_delaunay(mesh)).tocoo()
    assert L_flat.data[L_flat.row != L_flat.col].max() > 1.0
    double, fold = delaunay_double(mesh)
    n = mesh.n_vertices
    np.testing.assert_array_equal(fold, np.tile(np.arange(n), 2))
    assert double.area == pytest.approx(2 * mesh.area, rel=1e-12)
    op = cotan_laplacian(double, mass="lumped")
    copy = sp.csr_matrix((np.ones(2 * n), (np.arange(2 * n), fold)), shape=(2 * n, n))
    folded_L = 0.5 * (copy.T @ op.stiffness @ copy)
    folded_M = 0.5 * (copy.T @ op.mass @ copy)
    off = folded_L.tocoo()
    assert off.data[off.row != off.col].max() <= DELAUNAY_TOL
    ref_L, ref_M = robust_laplacian.mesh_laplacian(np.asarray(mesh.vertices),
                                                   np.asarray(mesh.faces))
    assert abs(folded_L - ref_L).max() <= 1e-12 * abs(ref_L).max()
    assert abs(folded_M - ref_M).max() <= 1e-12 * abs(ref_M).max()


def test_double_keeps_non_manifold_and_inconsistent_edges(planar):
    """A randomly flipped planar triangulation with one face reversed (its three edges run
    the same way on both sides; one of them is far from Delaunay, so the flips would take
    it if allowed) and a fourth face on one of its edges (non-manifold, glued as in the
    tufted cover): both copies of the reversed face keep their vertices and lengths while
    other faces flip; the folded operator is still symmetric with zero row sums, and the
    double covers the area twice."""
    p, _, bad = planar
    mesh = Mesh(p, bad)
    faces = mesh.faces.copy()
    weight = -cotan_stiffness(mesh).tocsr()                  # (cot α + cot β) / 2 per edge
    worst = np.asarray(weight[faces[:, [1, 2, 0]].ravel(), faces[:, [2, 0, 1]].ravel()])
    worst = worst.reshape(-1, 3).min(axis=1)
    on_boundary = np.isin(faces, mesh.boundary_vertices).any(axis=1)
    f = int(np.argmin(np.where(on_boundary, np.inf, worst)))  # beside the worst interior edge
    assert worst[f] < -1
    faces[f] = faces[f][[0, 2, 1]]
    apex = len(mesh.vertices)
    v = np.vstack([mesh.vertices, mesh.vertices[faces[f]].mean(axis=0) + [0, 0, 0.05]])
    odd = Mesh(v, np.vstack([faces, [[faces[f][1], faces[f][2], apex]]]))
    double, fold = delaunay_double(odd)
    m, n = odd.n_faces, odd.n_vertices
    flat = intrinsic_delaunay(odd, warn=False)               # mollified: these slivers grow
    kept = np.sort(flat.face_lengths[f])
    for slot in (f, m + f):
        assert set(fold[double.faces[slot]]) == set(faces[f])
        np.testing.assert_allclose(np.sort(double.face_lengths[slot]), kept, rtol=1e-12)
    assert double.area == pytest.approx(2 * flat.area, rel=1e-12)
    L, _ = _folded_matrices(odd)
    assert abs(L - L.T).max() <= 1e-12 * abs(L).max()
    assert np.abs(L.sum(axis=1)).max() <= 1e-12 * abs(L).max()
    assert (fold[double.faces] != np.vstack([odd.faces, odd.faces])).any()   # others flipped
    assert n == apex + 1


def test_non_manifold_spine_is_kept_and_the_spectrum_matches_robust_laplacian():
    """Three flat pages glued along a spine (tests/_meshes.py ``book``): the 16 spine edges
    are non-manifold and face angles near π on every page, so their cotangent weights are
    negative.  :func:`intrinsic_delaunay` never flips a non-manifold edge (documented in
    the module docstring): the spine and its negative weights stay, while robust_laplacian's
    tufted cover (Sharp & Crane 2020) flips them (all weights ≥ 0).  The spectrum does not
    suffer: the first 30 eigenvalues (lumped mass, analytic ones from ``book_spectrum``) are
    within 1.40 % mean / 3.08 % max of the analytic ones, robust_laplacian's within
    1.47 % / 3.09 % (measured); tolerance: no worse than robust_laplacian's mean, and 4 %
    at most (the O(h²) error of this 16 × 16 grid)."""
    robust_laplacian = pytest.importorskip("robust_laplacian")
    import scipy.linalg

    from _meshes import book, book_spectrum

    mesh = book(3, 16, eps=0.1)
    spine = mesh.edges[mesh.edge_face_counts == 3]
    assert len(spine) == 16 and (spine < 17).all()
    idt = intrinsic_delaunay(mesh, warn=False)
    assert {tuple(e) for e in spine.tolist()} <= edge_set(idt.faces)
    weight = -cotan_stiffness(idt).tocsr()[spine[:, 0], spine[:, 1]]
    assert (np.asarray(weight) < 0).all()
    ref_L, ref_M = robust_laplacian.mesh_laplacian(np.asarray(mesh.vertices),
                                                   np.asarray(mesh.faces))
    assert (ref_L - sp.diags(ref_L.diagonal())).max() <= 1e-12
    exact = book_spectrum(3, 30)[1:]
    errors = []
    for L, M in ((cotan_laplacian(mesh, mass="lumped", intrinsic=True).stiffness,
                  cotan_laplacian(mesh, mass="lumped").mass), (ref_L, ref_M)):
        vals = scipy.linalg.eigh(L.toarray(), M.toarray(), eigvals_only=True,
                                 subset_by_index=[0, 29])[1:]
        errors.append(np.abs(vals - exact) / exact)
    ours, peer = errors
    assert ours.mean() <= peer.mean() and ours.max() < 0.04


def test_double_glues_non_manifold_edges_as_the_tufted_cover():
    """On the double, the faces around a non-manifold edge are ordered by angle and each side
    is glued to the facing side of the next face (the tufted cover of Sharp & Crane 2020), so
    the spine edges flip: the folded operator is robust_laplacian's tufted Laplacian and
    lumped mass to rounding (measured 2e-15), with every weight ≥ 0, on the open book and on
    a closed surface (two tetrahedra sharing an edge, four faces on it).  Two pages at the
    same angle make the order ambiguous: that spine is kept as it is (weights < 0)."""
    robust_laplacian = pytest.importorskip("robust_laplacian")
    from _meshes import book, tetrahedra_on_an_edge

    for mesh in (book(3, 16, eps=0.1), tetrahedra_on_an_edge(3)):
        L, M = _folded_matrices(mesh)
        ref_L, ref_M = robust_laplacian.mesh_laplacian(np.asarray(mesh.vertices),
                                                       np.asarray(mesh.faces))
        assert abs(L - ref_L).max() <= 1e-12 * abs(ref_L).max()
        assert abs(M - ref_M).max() <= 1e-12 * abs(ref_M).max()
        assert sp.triu(L, 1).max() <= DELAUNAY_TOL
    ambiguous = book(3, 8, eps=0.1, angles=[0.0, 2.0, 2.0])
    L, _ = _folded_matrices(ambiguous)
    spine = ambiguous.edges[ambiguous.edge_face_counts == 3]
    assert (np.asarray(L.tocsr()[spine[:, 0], spine[:, 1]]) > 0).all()


def test_the_flipped_mesh_carries_its_own_edge_index():
    """intrinsic_delaunay hands the flips' edge bookkeeping to the returned Mesh (its cached
    edge index): equal to the index a fresh Mesh of the same faces computes."""
    mesh = read_mesh(data("camel_gallop/camel-gallop-03.off"))
    idt = intrinsic_delaunay(mesh, warn=False)
    fresh = Mesh(idt.vertices, idt.faces, face_lengths=idt.face_lengths)
    for ours, ref in zip(idt._edge_index, fresh._edge_index):
        np.testing.assert_array_equal(ours, ref)
    assert idt.mean_edge_length == fresh.mean_edge_length
