"""Heat-method geodesics (Crane et al. 2013) against analytic, exact (pygeodesic) and
single-source references; Varadhan's formula on the sphere."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.spatial import Delaunay
from threadpoolctl import threadpool_limits

from _checks import data
from _meshes import irregular_patch
from specgeo.datasets import flat_torus, icosphere, rectangle
from specgeo.distances import (HeatGeodesicSolver, exact_geodesic, face_gradient,
                               heat_geodesic, varadhan_distance)
from specgeo.errors import HeatTimeError, OperatorError, SpecgeoWarning
from specgeo.mesh import Mesh, read_mesh
from specgeo.operators import cotan_laplacian, cotan_stiffness
from specgeo.spectrum import eigenbasis


def mean_relative_error(d, ref):
    k = ref > 0
    return float(np.mean(np.abs(d[k] - ref[k]) / ref[k]))


def great_circle(mesh, p):
    return np.arccos(np.clip(mesh.vertices @ mesh.vertices[p], -1.0, 1.0))


def test_gradient_gives_the_cotangent_stiffness_and_exact_linear_gradients():
    """Gᵀ diag(A) G = L (both are ∫∇φ_i·∇φ_j) on an irregular sphere and on the intrinsic
    flat torus; the gradient of a linear function on a planar mesh has its exact norm."""
    rng = np.random.default_rng(0)
    sphere = icosphere(2)
    bumpy = Mesh(sphere.vertices * (1 + 0.1 * rng.random((sphere.n_vertices, 1))), sphere.faces)
    for mesh in (bumpy, flat_torus(1, 1, 12)):
        g = face_gradient(mesh)
        lap = g.T @ sp.diags(np.repeat(mesh.face_areas, 2)) @ g
        ref = cotan_stiffness(mesh)
        assert abs(lap - ref).max() <= 1e-12 * abs(ref).max()
    plane = rectangle(1, 1, 8)
    grad = (face_gradient(plane) @ (plane.vertices @ [3.0, -4.0, 0.0])).reshape(-1, 2)
    assert np.allclose(np.linalg.norm(grad, axis=1), 5.0, rtol=1e-12)


@pytest.fixture(scope="module")
def sphere5():
    mesh = icosphere(5)                     # 10242 vertices, unit sphere
    return mesh, HeatGeodesicSolver(mesh)


def test_sphere_against_great_circles_and_exact(sphere5):
    """Within 2 % mean relative error of the great-circle distance and of the exact
    polyhedral geodesic (measured 0.70 % and 0.68 %, m = 1).  The polyhedron itself is within
    0.015 % of the sphere, so both references agree far below the tolerance."""
    mesh, solver = sphere5
    d, exact = solver(0), exact_geodesic(mesh, 0)
    assert mean_relative_error(d, great_circle(mesh, 0)) < 0.02
    assert mean_relative_error(d, exact) < 0.02
    assert solver.t == pytest.approx(mesh.mean_edge_length ** 2) and solver.m == 1.0


def test_sphere_multi_source(sphere5):
    """Many sources: 0 at the nearest source (≥ 0 by the shift, ≤ 0.4h: measured 0.27h),
    within 2 % of the exact multi-source geodesic (measured 1.4 %), and within about h of
    the minimum of single-source solutions (mean measured 0.56 h; they differ most along the
    ridges, which the heat method smooths)."""
    mesh, solver = sphere5
    src = np.array([0, 100, 5000])
    d = solver(src)
    h = mesh.mean_edge_length
    assert d[src].min() >= 0 and d[src].max() <= 0.4 * h
    assert mean_relative_error(d, exact_geodesic(mesh, src)) < 0.02
    assert np.abs(d - np.min([solver(s) for s in src], axis=0)).mean() < h


def _graded_plane():
    """[0,2]×[0,1] Delaunay grid, x-spacing growing 7× left to right (vertex masses differ)."""
    u = np.linspace(0, 1, 50)
    x, y = np.meshgrid(2 * (u + 6 * u ** 2) / 7, np.linspace(0, 1, 30))
    p = np.column_stack([x.ravel(), y.ravel()])
    return Mesh(p, Delaunay(p).simplices)


def test_multi_source_uses_unit_mass_diracs():
    """Two sources with vertex masses in ratio 1 : 3 on a graded planar mesh.  Unit-mass
    Diracs (RHS e_s) keep both sources at ≈ 0 and the result at the minimum of the two
    single-source distances (measured: 0.15h and 0.08h mean).  Indicator sources (RHS B e_s,
    the bug this guards against) give 1.2h at the lighter source and 0.85h mean."""
    mesh = _graded_plane()
    v, h = mesh.vertices, mesh.mean_edge_length
    a = int(np.argmin(np.linalg.norm(v - [0.5, 0.5, 0], axis=1)))
    b = int(np.argmin(np.linalg.norm(v - [1.5, 0.5, 0], axis=1)))
    solver = HeatGeodesicSolver(mesh)
    mass = solver.op.mass.diagonal()
    assert mass[a] / mass[b] < 0.4
    d = solver([a, b])
    assert d[[a, b]].min() >= 0 and d[[a, b]].max() < 0.3 * h
    assert np.abs(d - np.minimum(solver(a), solver(b))).mean() < 0.2 * h
    euclid = np.minimum(np.linalg.norm(v - v[a], axis=1), np.linalg.norm(v - v[b], axis=1))
    assert np.abs(d - euclid).mean() < 0.3 * h          # measured 0.11 h


@pytest.mark.parametrize("boundary, tol", [("average", 0.02), ("neumann", 0.02),
                                           ("dirichlet", 0.04)])
def test_boundary_conditions_on_a_rectangle(boundary, tol):
    """Planar convex domain: geodesic = Euclidean distance.  Measured mean relative errors
    1.1 % (average), 1.1 % (Neumann), 2.3 % (Dirichlet, which bends the field near the
    boundary, as Crane et al. note)."""
    mesh = rectangle(2, 1, 60)
    p = int(np.argmin(np.linalg.norm(mesh.vertices - [1, 0.5, 0], axis=1)))
    d = heat_geodesic(mesh, p, boundary=boundary)
    assert mean_relative_error(d, np.linalg.norm(mesh.vertices - mesh.vertices[p], axis=1)) < tol


def test_intrinsic_flat_torus():
    """A face_lengths-only mesh: distances on the flat torus are Euclidean distances to the
    nearest periodic image (within 2 %; the lattice rows are ≈ √3/2 h apart)."""
    mesh = flat_torus(1.0, 1.0, 40)
    d = heat_geodesic(mesh, 0)
    # planar coordinates of the lattice, rebuilt from the ring-torus display embedding
    v = mesh.vertices
    x = np.mod(np.arctan2(v[:, 1], v[:, 0]), 2 * np.pi) / (2 * np.pi)
    ring = np.hypot(v[:, 0], v[:, 1]) - 1 / np.pi             # big radius max(a, 2b)/2π
    y = np.mod(np.arctan2(v[:, 2], ring), 2 * np.pi) / (2 * np.pi)
    delta = np.column_stack([x, y]) - [x[0], y[0]]
    delta -= np.round(delta)
    assert mean_relative_error(d, np.linalg.norm(delta, axis=1)) < 0.02


def test_components_and_unreferenced_vertices_are_unreachable():
    s = icosphere(2)
    two = Mesh(np.vstack([s.vertices, s.vertices + 3, [[9, 9, 9]]]),
               np.vstack([s.faces, s.faces + s.n_vertices]))
    d = heat_geodesic(two, 5)
    n = s.n_vertices
    assert np.isinf(d[n:]).all() and np.isfinite(d[:n]).all()
    assert np.allclose(d[:n], heat_geodesic(s, 5), atol=1e-10)
    both = heat_geodesic(two, [5, n + 5])
    assert np.allclose(both[n:2 * n], heat_geodesic(s, 5), atol=1e-10)
    with pytest.raises(ValueError, match="not on any"):
        heat_geodesic(two, 2 * n)


@pytest.mark.parametrize("name", ["faust/tr_reg_000.off"])
def test_shared_data_mesh_against_exact(name):
    """FAUST registration (6890 vertices, closed, Delaunay-like): 2 % mean relative error
    against pygeodesic, averaged over 3 sources (measured 1.1–1.5 % each)."""
    mesh = read_mesh(data(name))
    solver = HeatGeodesicSolver(mesh)
    src = [0, 2000, 5000]
    err = [mean_relative_error(solver(s), exact_geodesic(mesh, s)) for s in src]
    assert np.mean(err) < 0.02


def test_intrinsic_heat_method_on_non_delaunay_meshes():
    """camel-gallop-03 (14 % negative cotangent weights) and an independent 5 000-vertex
    remesh of the TOSCA cat (fast_simplification, obtuse triangles, open): on the input
    triangulation u turns negative far from the source and the method fails (measured 11 %
    and 38 %); the whole method on the intrinsic Delaunay triangulation (default) is as
    accurate as potpourri3d's (measured 2.29 % vs 2.28 %, 2.13 % vs 2.14 %), the old
    intrinsic heat step alone (robust=True) in between.  Tolerance: 2 % relative above
    potpourri3d, which solves the Poisson step with ``L + 10⁻⁶ I`` instead of exactly (that
    shift moves its error by up to 5 % relative either way)."""
    pp3d = pytest.importorskip("potpourri3d")
    simplify = pytest.importorskip("fast_simplification").simplify
    camel = read_mesh(data("camel_gallop/camel-gallop-03.off"))
    cat = read_mesh(data("tosca/cat10.off"))
    cat5k = Mesh(*simplify(np.array(cat.vertices), np.array(cat.faces), 0.5))
    for mesh, src in ((camel, 2501), (cat5k, 0)):
        exact = exact_geodesic(mesh, src)
        ours = mean_relative_error(heat_geodesic(mesh, src), exact)
        peer = mean_relative_error(pp3d.MeshHeatMethodDistanceSolver(
            mesh.vertices, mesh.faces).compute_distance(src), exact)
        plain = mean_relative_error(heat_geodesic(mesh, src, intrinsic=False), exact)
        robust = mean_relative_error(heat_geodesic(mesh, src, robust=True, intrinsic=False),
                                     exact)
        assert ours <= 1.02 * peer and ours < 0.03
        assert plain > 0.1 and ours < robust < plain


def test_boundary_slivers_flip_on_the_double():
    """A random-point patch whose boundary is the 4 corners of the square (every boundary
    edge faces an angle near π, tests/_meshes.py): the whole method runs on the intrinsic
    Delaunay double (:func:`specgeo.mesh.delaunay_double`), where those edges flip, as in
    potpourri3d's tufted cover.  Against exact polyhedral geodesics, from two boundary
    corners and an interior vertex: measured 2.297 %, 2.932 %, 3.886 % (potpourri3d 2.297 %,
    2.932 %, 4.093 %; the Neumann half of ``boundary="average"`` is what a boundary source
    sees, hence the equality).  Keeping the boundary edges unflipped (before) gave 16.3 %,
    20.7 %, 14.7 %, like the input triangulation (15.9 %, 20.9 %, 14.9 %).  Tolerance: 1 %
    relative above potpourri3d."""
    pp3d = pytest.importorskip("potpourri3d")
    mesh = irregular_patch(400)
    solver = HeatGeodesicSolver(mesh)
    assert solver.fold is not None and solver.mesh.n_vertices == 2 * mesh.n_vertices
    peer = pp3d.MeshHeatMethodDistanceSolver(mesh.vertices, mesh.faces)
    for src in (0, 1, 200):
        exact = exact_geodesic(mesh, src)
        ours = mean_relative_error(solver(src), exact)
        assert ours <= 1.01 * mean_relative_error(peer.compute_distance(src), exact)
        assert ours < 0.045
        assert mean_relative_error(heat_geodesic(mesh, src, intrinsic=False), exact) > 0.1


def test_heat_time_outside_the_spectrum_is_refused():
    """Unit sphere: t = 1e-100 underflows (the heat never leaves the source's rings) and
    t = 1e300 leaves u constant to rounding; both raise HeatTimeError naming the usable
    range [1/λ_max, 1e8/λ₂] (λ₂ = 2 here: 1e8/λ₂ ≈ 5e7; three inverse iterations give an
    upper bound of λ₂ within 15 %), after a warning."""
    mesh = icosphere(3)
    for t in (1e-100, 1e300):
        with pytest.warns(SpecgeoWarning, match="usable range"):
            with pytest.raises(HeatTimeError, match=r"usable range \[0\.00\d+, 4\.\d+e\+07\]"):
                HeatGeodesicSolver(mesh, t=t)(0)
    solver = HeatGeodesicSolver(mesh)
    lo, hi = solver.usable_t
    assert lo < solver.t < hi and 0.85 * 5e7 < hi <= 5e7


def test_bad_arguments():
    mesh = rectangle(1, 1, 6)
    with pytest.raises(ValueError, match="boundary"):
        HeatGeodesicSolver(mesh, boundary="robin")
    with pytest.raises(ValueError, match="t must"):
        HeatGeodesicSolver(mesh, t=-1.0)
    with pytest.raises(ValueError, match="lumped"):
        HeatGeodesicSolver(mesh, mass="fem", robust=True)
    solver = HeatGeodesicSolver(mesh, boundary="dirichlet")
    with pytest.raises(ValueError, match="boundary"):
        solver(int(mesh.boundary_vertices[0]))
    with pytest.raises(IndexError):
        solver(10 ** 6)
    with pytest.raises(ValueError, match="vertex indices"):
        solver([])
    # m = t / h² with h the mean edge length of the triangulation used, here the intrinsic
    # double of the open square (closed: the mean of its face sides; boundary edges count
    # once and interior edges twice, as in potpourri3d's tufted cover)
    fixed = HeatGeodesicSolver(mesh, t=0.5)
    h = np.sqrt(fixed.mesh.squared_edge_lengths).mean()
    assert fixed.m == pytest.approx(0.5 / h ** 2)
    assert h == pytest.approx(mesh.mean_edge_length, rel=0.05)


@pytest.fixture(scope="module")
def sphere3_basis():
    mesh = icosphere(3)                     # 642 vertices: a full dense basis is cheap
    with threadpool_limits(1):
        op = cotan_laplacian(mesh, mass="lumped")   # lumped: exp(−tL̃) stays positive
        return mesh, op, eigenbasis(op, mesh.n_vertices, method="dense")


def test_varadhan_converges_on_the_sphere(sphere3_basis):
    """With the exact discrete heat kernel (all eigenpairs), for 0.3 < d < 1.5: the error
    of √(−4t log K_t) falls as t decreases towards the mesh scale (measured 100 %, 38 %,
    4.3 % at t = 0.4, 0.2, 0.1 ≈ 4.4 h²), the normalized form K_t/K_t(p,p) much faster
    (7.5 %, 3.4 %, 1.9 %); below ≈ 4h² the mesh no longer resolves the kernel."""
    mesh, _, basis = sphere3_basis
    ref = great_circle(mesh, 0)
    band = (ref > 0.3) & (ref < 1.5)
    err = lambda d: np.mean(np.abs(d[band] - ref[band]) / ref[band])  # noqa: E731
    plain = [err(varadhan_distance(basis, 0, t)) for t in (0.4, 0.2, 0.1)]
    normal = [err(varadhan_distance(basis, 0, t, normalize=True)) for t in (0.4, 0.2, 0.1)]
    assert plain[0] > plain[1] > plain[2] and plain[2] < 0.06
    assert normal[0] > normal[1] > normal[2] and normal[2] < 0.025
    assert varadhan_distance(basis, 0, 0.1, normalize=True)[0] == 0.0


@pytest.mark.filterwarnings("ignore:heat kernel:specgeo.errors.SpecgeoWarning")
def test_varadhan_spectrum_free_matches_full_basis(sphere3_basis):
    """The rational heat (error ≤ 1.1e−7 ‖δ_p‖_B) against the full basis where K_t is far
    above that error (d < 1.5 at t = 0.1: K ≥ 3e−3 K(p,p)); relative 1e−4 on d.  Farther
    away the rational error exceeds K and the distance is inf (with a warning)."""
    pytest.importorskip("specgeo.kernels.rational")
    mesh, op, basis = sphere3_basis
    band = great_circle(mesh, 0) < 1.5
    d_free = varadhan_distance(op, 0, 0.1)
    d_full = varadhan_distance(basis, 0, 0.1)
    assert np.allclose(d_free[band], d_full[band], rtol=1e-4)


def test_varadhan_warns_where_the_kernel_vanishes(sphere3_basis):
    _, _, basis = sphere3_basis
    with pytest.warns(SpecgeoWarning, match="not positive"):
        d = varadhan_distance(basis.truncate(30), 0, 0.01)
    assert np.isinf(d).any() and not np.isnan(d).any()
    with pytest.raises(ValueError, match="t must"):
        varadhan_distance(basis, 0, 0.0)
    with pytest.raises(TypeError):
        varadhan_distance(basis.eigenvectors, 0, 0.1)


def test_dirichlet_heat_step_needs_interior_vertices():
    tri = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    with pytest.raises(OperatorError, match="interior"):
        HeatGeodesicSolver(tri, boundary="average")


def test_dirichlet_step_by_capacitance_matches_its_own_factorization(monkeypatch):
    """boundary="average": the Dirichlet solve through the Neumann factorization and the
    boundary's capacitance matrix equals the direct factorization of the interior system."""
    import sys

    module = sys.modules[HeatGeodesicSolver.__module__]
    mesh = rectangle(1.0, 0.7, 12)
    monkeypatch.setattr(module, "CAPACITANCE_MAX", 1e9)
    by_capacitance = HeatGeodesicSolver(mesh, boundary="average")
    monkeypatch.setattr(module, "CAPACITANCE_MAX", 0.0)
    direct = HeatGeodesicSolver(mesh, boundary="average")
    assert type(by_capacitance._heat[1]) is not type(direct._heat[1])
    for s in (0, mesh.n_vertices // 2, int(mesh.boundary_vertices[3])):
        u, ref = by_capacitance.heat(s), direct.heat(s)
        assert np.abs(u - ref).max() <= 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize("boundary", ["neumann", "average"])
def test_cholesky_backends_give_the_same_distances(boundary):
    """The default backend (cvxopt's CHOLMOD with one AMD ordering shared by the heat and the
    Poisson factorization) and cholespy's CHOLMOD solve the same SPD systems: distances agree
    to 1e-9 of the diameter (measured ~1e-13; both are backward stable, cond ≈ 1e5 here),
    on a closed mesh, on an open one (the intrinsic double, with the capacitance matrix of
    ``boundary="average"``), and with the tufted heat step (``robust=True``: the ordering is
    that of the union of the two patterns)."""
    pytest.importorskip("cvxopt")
    for mesh, kwargs in ((icosphere(3), {}), (irregular_patch(300), {}),
                         (irregular_patch(300), dict(robust=True, intrinsic=False))):
        fast = HeatGeodesicSolver(mesh, boundary=boundary, **kwargs)
        ref = HeatGeodesicSolver(mesh, boundary=boundary, backend="cholespy", **kwargs)
        assert fast._poisson._fac.backend == "cvxopt" and ref._heat[0].backend == "cholespy"
        for s in (0, mesh.n_vertices // 2):
            d, dref = fast(s), ref(s)
            assert np.abs(d - dref).max() <= 1e-9 * dref.max()


def test_non_manifold_book_against_its_exact_distances():
    """Three flat pages glued along a spine of non-manifold edges facing angles near π
    (tests/_meshes.py ``book``; exact distances unfold two pages into one plane).  The solver
    runs on the double, where the spine edges flip as in the tufted cover (Sharp & Crane
    2020): as accurate as potpourri3d from every source (measured 1.251 % vs 1.245 %,
    1.205 % vs 1.200 %, and beside the spine 1.643 % vs 1.643 %; with the spine kept, as
    before, 2.15 % there).  Tolerance: 1 % relative above potpourri3d."""
    pp3d = pytest.importorskip("potpourri3d")
    from _meshes import book, book_distance

    mesh = book(3, 24, eps=0.1)
    solver = HeatGeodesicSolver(mesh)
    assert solver.fold is not None
    peer = pp3d.MeshHeatMethodDistanceSolver(mesh.vertices, mesh.faces)
    for src in (mesh.n_vertices // 2, mesh.n_vertices - 5, 30):      # 30: beside the spine
        exact = book_distance(mesh, src)
        ours = mean_relative_error(solver(src), exact)
        assert ours <= 1.01 * mean_relative_error(peer.compute_distance(src), exact)


def test_closed_non_manifold_surface_runs_on_the_tufted_double():
    """Two tetrahedra sharing an edge (closed, four faces on each spine edge): the solver
    takes the double for the non-manifold edges although there is no boundary, and agrees
    with potpourri3d's tufted-cover heat method to 3e-5 of the diameter (measured; on the
    mesh's own intrinsic Delaunay triangulation, spine kept, 2e-3).  Tolerance 1e-4: the
    two differ by potpourri3d's 1e-6 shift of the Poisson step."""
    pp3d = pytest.importorskip("potpourri3d")
    from _meshes import tetrahedra_on_an_edge

    mesh = tetrahedra_on_an_edge(4)
    assert len(mesh.boundary_vertices) == 0
    solver = HeatGeodesicSolver(mesh)
    assert solver.fold is not None
    peer = pp3d.MeshHeatMethodDistanceSolver(mesh.vertices, mesh.faces)
    for src in (2, 4, 100):
        d, ref = solver(src), peer.compute_distance(src)
        assert np.abs(d - ref).max() <= 1e-4 * ref.max()
