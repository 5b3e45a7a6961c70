"""Geodesic distance by the heat method (Crane, Weischedel & Wardetzky 2013, "Geodesics in
heat"), and Varadhan's formula (references §6).

Heat method, for sources γ (one vertex or many):

1. ``(B + tL) u = Σ_{s∈γ} e_s`` — one backward-Euler step of the heat flow from unit-mass
   Diracs ``δ_s = B⁻¹ e_s`` (``(B + tL)u = B δ``), so every source emits the same heat
   whatever its vertex mass, and equidistant points from two sources get equal heat;
2. ``X = −∇u / |∇u|`` per face (0 where ``∇u = 0``);
3. ``L φ = ∫ ∇φ_i · X`` — the weak form of ``Δφ = ∇·X``, i.e. φ minimizes
   ``∫ |∇φ − X|²``; ``L`` is singular on a closed component and solved grounded (one pinned
   vertex, exact since the right-hand side sums to 0 on each component);
4. shift φ on each component so that its smallest value over the sources there is 0;
   vertices of components without a source are at distance ``inf``.

By default (``intrinsic=True``) all four steps run on the intrinsic Delaunay triangulation
of the mesh (:func:`specgeo.mesh.intrinsic_delaunay`; Fisher, Springborn, Bobenko &
Schröder 2007, mollified as in Sharp & Crane 2020): the same vertices and surface, but an
M-matrix heat step (``u > 0``, a maximum principle) and gradients in each intrinsic face's
own 2-D layout (the flipped faces have no 3-D embedding).  This is what keeps the method
accurate on remeshed scans with obtuse triangles (measured in docs/filters.md).  On a mesh
with boundary or non-manifold edges the triangulation is that of the mesh's *double*
(:func:`specgeo.mesh.delaunay_double`: two mirror copies glued along the boundary, and
around non-manifold edges each face to the next one, the tufted cover of Sharp & Crane 2020
on which potpourri3d's robust heat method runs), so that the boundary and non-manifold
edges flip too; the operators are folded back onto the mesh's vertices.  A boundary
edge facing an obtuse angle otherwise keeps a negative cotangent weight (measured on the
shrec16 holes_horse_1 mesh from boundary vertex 10: 2.67 % mean relative error unflipped,
1.63 % on the double, as potpourri3d; docs/accuracy.md §4).

``t = m h²`` with h the mean edge length of the triangulation used (the intrinsic Delaunay
one by default, or its double, whose interior edges count twice and boundary edges once, as
in potpourri3d; its edges are shorter than a sliver mesh's), the paper's ``m = 1``.  Heat
times are checked against the spectrum: outside ``1/λ_max ≤ t ≤ 10⁸/λ₂`` (``λ_max`` the
Gershgorin bound of ``B⁻¹L``, ``λ₂`` by three inverse iterations) a
:class:`~specgeo.errors.SpecgeoWarning` names the usable range, and a query raises
:class:`~specgeo.errors.HeatTimeError` when the computed heat underflows to zero at vertices
it must reach, or is constant to rounding (no gradient left).  Boundary conditions of the
heat step: ``"neumann"`` (the default, as potpourri3d: never more than 1.05× its error on
the 93 open-mesh sources measured in docs/accuracy.md §4), ``"dirichlet"`` (u = 0 on the
boundary) or ``"average"`` of the two (the paper's recommendation: the lower mean error
there, but up to 1.30× potpourri3d's on one mesh; a source on the boundary then only gets its
Neumann half).  The two sparse matrices are factorized once by
:class:`HeatGeodesicSolver`, so each query costs two triangular solves and two sparse
products.  Gradients are computed intrinsically, from edge lengths in a 2-D frame per face,
so a :class:`~specgeo.mesh.Mesh` with ``face_lengths`` works too; ``L = Gᵀ diag(A) G`` is the
cotangent stiffness (see :func:`face_gradient`).

Varadhan: ``d(p, q) = lim_{t→0} √(−4t log K_t(p, q))`` (see :func:`varadhan_distance`).
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ..errors import HeatTimeError, OperatorError, SourceError, SpecgeoWarning
from ..filters import heat
from ..kernels import truncated
from ..linalg import amd_ordering, choose_backend, factorize, restrict_ordering
from ..mesh.core import Mesh
from ..mesh.intrinsic import check_metric, delaunay_double, intrinsic_delaunay
from ..operators.base import Operator
from ..operators import cotangent
from ..operators.cotangent import cotan_laplacian
from ..operators.pointcloud import robust_mesh_laplacian
from ..sources import check_free
from ..spectrum.basis import Basis
from ._solvers import GroundedLaplacian, dirac_solver

BOUNDARY = ("average", "neumann", "dirichlet")


def face_gradient(mesh: Mesh) -> sp.csr_matrix:
    """The (2m, n) gradient of piecewise-linear functions: rows ``2f, 2f+1`` are ``∇u`` on face
    f in a 2-D frame of that face (corner 0 at the origin, corner 1 on the x axis), laid out
    from the squared edge lengths only.  Degenerate faces get zero rows.

    ``Gᵀ diag(A ⊗ 1₂) G`` is the cotangent stiffness (both are ``∫ ∇φ_i · ∇φ_j``).

    Parameters
    ----------
    mesh : Mesh
        The triangulation; its ``face_lengths`` (an intrinsic triangulation) are used when
        present, else the lengths of its embedded edges.

    Returns
    -------
    (2m, n) scipy.sparse.csr_matrix
        G, with m faces and n vertices.
    """
    sq = mesh.squared_edge_lengths
    area = mesh.face_areas
    ok = area > 1e-12 * sq.max(axis=1)
    c = np.sqrt(np.where(ok, sq[:, 2], 1.0))                 # |p0 p1|: corner 1 at (c, 0)
    x = (sq[:, 1] + sq[:, 2] - sq[:, 0]) / (2.0 * c)         # corner 2 at (x, y)
    y = np.where(ok, 2.0 * area / c, 1.0)
    gx = np.stack([-1.0 / c, 1.0 / c, np.zeros_like(c)], axis=1)
    gy = np.stack([(x - c) / (c * y), -x / (c * y), 1.0 / y], axis=1)
    gx[~ok] = gy[~ok] = 0.0
    m = mesh.n_faces
    rows = np.repeat(np.stack([2 * np.arange(m), 2 * np.arange(m) + 1], axis=1), 3, axis=1)
    vals = np.concatenate([gx, gy], axis=1)
    cols = np.concatenate([mesh.faces, mesh.faces], axis=1)
    return sp.csr_matrix((vals.ravel(), (rows.ravel(), cols.ravel())),
                         shape=(2 * m, mesh.n_vertices))


#: the Dirichlet heat step of ``boundary="average"`` reuses the Neumann factorization
#: (:class:`_Capacitance`) when the mesh has at most ``CAPACITANCE_MAX·√n`` boundary
#: vertices: one solve per boundary vertex costs ~1/150 of a factorization at 40k vertices
#: (measured), and the break-even grows like √n
CAPACITANCE_MAX = 0.3


class _Capacitance:
    """Solves the Dirichlet system ``A_II x_I = b_I`` with a factorization of the Neumann
    matrix A (all free vertices) and the capacitance matrix of the k boundary vertices
    (Sherman–Morrison–Woodbury): ``x = A⁻¹(b + Eμ)`` with ``E`` the boundary columns of the
    identity and ``(EᵀA⁻¹E) μ = −EᵀA⁻¹b``, so that ``x_B = 0`` and ``(Ax)_I = b_I``."""

    def __init__(self, factor, free, interior, boundary):
        self._factor, n = factor, len(free)
        self._inner = np.searchsorted(free, interior)
        self._bnd = np.searchsorted(free, boundary)
        e = np.zeros((n, len(boundary)))
        e[self._bnd, np.arange(len(boundary))] = 1.0
        self._w = factor.solve(e)                                     # A⁻¹ E
        self._cap = scipy.linalg.cho_factor(self._w[self._bnd])       # EᵀA⁻¹E (SPD)

    def solve(self, b):
        r = np.zeros(len(self._w))
        r[self._inner] = b
        y = self._factor.solve(r)
        x = y - self._w @ scipy.linalg.cho_solve(self._cap, y[self._bnd])
        return x[self._inner]


class HeatGeodesicSolver:
    """Heat-method geodesic distances on a triangle mesh, factorized once for many queries.

    Parameters
    ----------
    mesh : Mesh
    t : heat time; default ``m · h²`` with h the mean edge length
    m : the time factor used when ``t`` is None (the paper's m = 1)
    mass : mass matrix of the heat step (``"lumped"`` as in the paper; see
        :func:`~specgeo.operators.cotan_laplacian`)
    intrinsic : run the whole method (heat step, gradient, divergence, Poisson) on the
        intrinsic Delaunay triangulation (default; see the module docstring).  With
        ``intrinsic=False`` it runs on the input triangulation: on non-Delaunay meshes the
        cotangent ``B + tL`` is then not an M-matrix, ``u`` turns negative far from the
        sources and the gradient directions there are wrong (measured on camel-gallop-03:
        48 % mean relative error over three sources, 2.4 % intrinsic; docs/filters.md)
    robust : take only the heat step with the tufted intrinsic-Delaunay Laplacian of
        :func:`~specgeo.operators.robust_mesh_laplacian` (Sharp & Crane 2020) built from the
        input mesh (the behaviour before ``intrinsic`` existed; 2.8 % on camel-gallop-03)
    boundary : ``"neumann"`` (default), ``"average"`` or ``"dirichlet"`` for the heat step;
        all three are the same problem on a closed mesh
    backend : the Cholesky backend of the two factorizations (heat step and Poisson step;
        :func:`specgeo.linalg.factorize`).  ``"auto"`` (default) takes the one that
        factorizes fastest, ``"cvxopt"`` when installed, with one AMD ordering for both
        matrices (the precompute at 40k vertices: about half of ``"cholespy"``'s; but a
        query costs 1.4–1.8× as much, so ``"cholespy"`` is the better choice beyond about
        20 queries at 7k vertices and 35–60 at 40k; measured in docs/filters.md)

    Attributes
    ----------
    t, m : the heat time and its factor ``t / h²``
    mesh : the triangulation used (the intrinsic Delaunay one by default; on a mesh with
        boundary or non-manifold edges its double, with 2n vertices, see
        :func:`specgeo.mesh.delaunay_double`)
    fold : (2n,) int, the input vertex of each vertex of ``mesh`` when it is the double,
        else None
    op : the cotangent :class:`~specgeo.operators.Operator` used
    usable_t : (t_min, t_max) the heat times the spectrum allows (see the module docstring)

    Raises
    ------
    HeatTimeError
        the heat step cannot be factorized at this ``t`` (at construction), or its solution
        under- or overflows (at a query).

    Example
    -------
    >>> solver = HeatGeodesicSolver(mesh)
    >>> d = solver(0)              # from vertex 0
    >>> d = solver([0, 10, 200])   # to the nearest of three sources
    """

    def __init__(self, mesh: Mesh, t: float | None = None, m: float = 1.0,
                 mass: str = "lumped", boundary: str = "neumann", robust: bool = False,
                 intrinsic: bool = True, *, backend: str = "auto"):
        if not isinstance(mesh, Mesh):
            raise TypeError(f"mesh must be a Mesh, got {type(mesh).__name__}")
        if boundary not in BOUNDARY:
            raise ValueError(f"boundary must be one of {BOUNDARY}, got {boundary!r}")
        if robust and mass != "lumped":
            raise ValueError("robust=True uses the lumped intrinsic-Delaunay mass; "
                             f"mass={mass!r} cannot be combined with it")
        if t is None and not (np.isfinite(m) and m > 0):
            raise ValueError(f"m must be finite and positive, got {m}")
        if t is not None and not (np.isfinite(t) and t > 0):
            raise ValueError(f"t must be finite and positive, got {t}")
        check_metric(mesh)
        heat_op = robust_mesh_laplacian(mesh) if robust else None
        boundary_vertices = mesh.boundary_vertices
        self.fold = None
        if intrinsic and (len(boundary_vertices) or (mesh.edge_face_counts > 2).any()):
            self.mesh, self.fold = delaunay_double(mesh)
            self.op, self._grad, areas = _folded(self.mesh, self.fold, mesh.n_vertices, mass)
        else:
            self.mesh = intrinsic_delaunay(mesh, warn=False) if intrinsic else mesh
            self.op = cotan_laplacian(self.mesh, mass=mass)
            self._grad, areas = face_gradient(self.mesh), self.mesh.face_areas
        # on the closed double every edge has two sides: its mean edge length is the mean of
        # the face sides (no edge index of the 2n-vertex double needed)
        h2 = (self.mesh.mean_edge_length if self.fold is None else
              float(np.sqrt(self.mesh.squared_edge_lengths).mean())) ** 2
        self.t = float(m * h2 if t is None else t)
        self.m = self.t / h2
        heat_op = heat_op or self.op
        self.boundary = boundary
        self._div = self._grad.T.multiply(np.repeat(areas, 2)).tocsr()  # Gᵀ A
        heat_matrix = (heat_op.mass + self.t * heat_op.stiffness).tocsr()
        free = ~self.op.constrained
        interior = free.copy()
        interior[boundary_vertices] = False
        if len(boundary_vertices) == 0:
            boundary = "neumann"
        self._systems = [np.flatnonzero(s) for s, use in
                         ((free, boundary != "dirichlet"), (interior, boundary != "neumann"))
                         if use]
        if boundary != "neumann" and len(self._systems[-1]) == 0:
            raise OperatorError("the mesh has no interior vertex for the Dirichlet heat step")
        # each factorization serves a few solves: "auto" picks the fastest to factorize, and
        # its ordering is computed once for the heat and the Poisson matrix (one pattern)
        backend = choose_backend(backend, spd=True, solves="few")
        order = (amd_ordering(heat_matrix if heat_op is self.op else
                              abs(heat_matrix) + abs(self.op.stiffness))
                 if backend == "cvxopt" else None)

        def cholesky(vertices):
            return factorize(heat_matrix[vertices][:, vertices].tocsc(), spd=True,
                             backend=backend, ordering=None if order is None else
                             restrict_ordering(order, vertices))

        self._poisson = GroundedLaplacian(self.op, backend=backend, ordering=order)
        self.usable_t = _usable_times(self.op, self._poisson)
        lo, hi = self.usable_t
        if not lo <= self.t <= hi:
            warnings.warn(f"heat time t = {self.t:.3g} (m = {self.m:.3g}) is outside the usable range "
                          f"[{lo:.3g}, {hi:.3g}] of this mesh (1/λ_max to 1e8/λ₂): the heat "
                          "step may under- or overflow", SpecgeoWarning, stacklevel=2)
        try:
            self._heat = [cholesky(v) for v in self._systems[:1]]
            if len(self._systems) == 2:       # "average": Dirichlet from the Neumann factor?
                bnd = np.flatnonzero(free & ~interior)
                self._heat.append(
                    _Capacitance(self._heat[0], self._systems[0], self._systems[1], bnd)
                    if len(bnd) <= CAPACITANCE_MAX * np.sqrt(len(self._systems[0])) else
                    cholesky(self._systems[1]))
        except (RuntimeError, ValueError) as exc:
            raise HeatTimeError(f"heat step B + tL cannot be factorized at t = {self.t:.3g} "
                                f"(m = t/h² = {self.m:.3g}) "
                                f"({exc}); use t in the usable range "
                                f"[{lo:.3g}, {hi:.3g}] of this mesh") from exc
        self._is_boundary = np.zeros(self.op.n, bool)
        self._is_boundary[boundary_vertices] = True

    def heat(self, sources) -> np.ndarray:
        """Step 1: ``u`` with ``(B + tL) u = Σ_s e_s`` (the average of the Neumann and
        Dirichlet solutions for ``boundary="average"``)."""
        s = self._sources(sources)
        rhs = np.zeros(self.op.n)
        rhs[s] = 1.0
        u = np.zeros(self.op.n)
        for v, fac in zip(self._systems, self._heat):
            u[v] += fac.solve(rhs[v]) / len(self._systems)
        self._check_heat(u, s)
        return u

    def _check_heat(self, u: np.ndarray, s: np.ndarray) -> None:
        """Raise :class:`HeatTimeError` where ``u`` cannot carry a gradient: zero (underflow)
        on vertices of a source's component off the boundary, not finite, or constant to
        rounding there (overflow of ``t·λ₂``)."""
        labels = self._poisson.labels
        reach = np.isin(labels, labels[s]) & (labels >= 0)
        if self.boundary != "neumann":
            reach &= ~self._is_boundary
        lo, hi = self.usable_t
        where = (f"use t in the usable range [{lo:.3g}, {hi:.3g}] of this mesh "
                 f"(m = t/h² in [{lo / self.t * self.m:.3g}, {hi / self.t * self.m:.3g}])")
        at = f"t = {self.t:.3g} (m = {self.m:.3g})"
        ur = u[reach]
        if not np.isfinite(ur).all():
            raise HeatTimeError(f"heat step at {at} is not finite; {where}")
        zero = int((ur == 0).sum())
        if zero:
            raise HeatTimeError(f"heat time {at} is too short: the heat step underflows to 0 "
                                f"at {zero} of {len(ur)} vertices it must reach; {where}")
        if len(ur) > 1 and np.ptp(ur) <= 1e-12 * np.abs(ur).max():
            raise HeatTimeError(f"heat time {at} is too long: the heat step is constant to "
                                f"rounding (no gradient left); {where}")

    def __call__(self, sources) -> np.ndarray:
        """(n,) distances to the nearest of ``sources`` (an int or 1-D int array)."""
        s = self._sources(sources)
        grad = (self._grad @ self.heat(s)).reshape(-1, 2)
        norm = np.linalg.norm(grad, axis=1, keepdims=True)
        x = -np.divide(grad, norm, out=np.zeros_like(grad), where=norm > 0)
        phi = self._poisson.solve(self._div @ x.ravel())
        labels = self._poisson.labels
        low = np.full(labels.max() + 1, np.inf)
        np.minimum.at(low, labels[s], phi[s])
        shift = low[np.maximum(labels, 0)]
        reached = (labels >= 0) & np.isfinite(shift)
        return np.where(reached, phi - np.where(reached, shift, 0.0), np.inf)

    def _sources(self, sources) -> np.ndarray:
        s = np.asarray(sources)
        if s.dtype.kind not in "iu" or s.ndim > 1 or s.size == 0:
            raise ValueError("sources must be one or more vertex indices (an int or a "
                             f"non-empty 1-D int array), got dtype {s.dtype}, shape {s.shape}")
        s = np.atleast_1d(s).astype(np.int64)
        if s.min() < 0 or s.max() >= self.op.n:
            raise IndexError(f"source index out of range [0, {self.op.n}): "
                             f"{s[(s < 0) | (s >= self.op.n)][:5]}")
        check_free(self.op, s, "sources")
        if self.boundary == "dirichlet" and self._is_boundary[s].any():
            raise SourceError(f"sources {s[self._is_boundary[s]][:5]} lie on the boundary, "
                              "where the Dirichlet heat step vanishes; use boundary='average' "
                              "or 'neumann'")
        return s


def _folded(double: Mesh, fold: np.ndarray, n: int, mass: str):
    """The cotangent :class:`Operator`, the gradient and the face areas of a mesh on its
    intrinsic Delaunay double (:func:`~specgeo.mesh.delaunay_double`), for the functions of
    the mesh (mirror-symmetric on the double): with the copy matrix ``P``, ``½ Pᵀ L P``,
    ``½ Pᵀ B P``, ``G P`` and half the double's face areas (each point of the surface is
    covered twice), so that ``Gᵀ diag(A) G`` is still the stiffness.  A face whose mirror
    image is face ``f + m`` (all faces away from the boundary, whose flips were the same on
    both sheets) enters once, on the mesh's own vertices, with its full weight instead of
    twice with half of it, so that the operator costs about what the mesh's own does."""
    m = double.n_faces // 2
    faces, lengths = double.faces, double.face_lengths
    back = [0, 2, 1]
    folded = fold[faces[:m]]
    once = (((faces[m:] == (faces[:m][:, back] + n) % (2 * n)).all(axis=1))
            & (np.abs(lengths[m:] - lengths[:m][:, back])
               <= 1e-12 * np.abs(lengths[:m][:, back])).all(axis=1)
            & (folded[:, 0] != folded[:, 1]) & (folded[:, 1] != folded[:, 2])
            & (folded[:, 2] != folded[:, 0]))
    twice = np.concatenate([np.flatnonzero(~once), m + np.flatnonzero(~once)])
    copy = sp.csr_matrix((np.ones(len(fold)), (np.arange(len(fold)), fold)),
                         shape=(len(fold), n))
    pieces = [(Mesh(double.vertices[:n], folded[once], face_lengths=lengths[:m][once]),
               1.0, None),
              (Mesh(double.vertices, faces[twice], face_lengths=lengths[twice]), 0.5, copy)]

    def fold_back(matrix, to_mesh):
        return matrix if to_mesh is None else to_mesh.T @ matrix @ to_mesh

    stiffness = mass_matrix = 0
    grads, areas = [], []
    for piece, w, to_mesh in pieces:
        if piece.n_faces == 0:
            continue
        # the pieces' metric is the checked double's: assembled without cotan_laplacian's
        # checks (which would index the pieces' edges again)
        stiffness = stiffness + w * fold_back(cotangent.cotan_stiffness(piece), to_mesh)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SpecgeoWarning)   # already warned by the stiffness
            mass_matrix = mass_matrix + w * fold_back(cotangent.mass_matrix(piece, mass),
                                                      to_mesh)
        gradient = face_gradient(piece)
        grads.append(gradient if to_mesh is None else gradient @ to_mesh)
        areas.append(w * piece.face_areas)
    stiffness, mass_matrix = sp.csr_matrix(stiffness), sp.csr_matrix(mass_matrix)
    constrained = np.asarray(mass_matrix.sum(axis=1)).ravel() <= 0
    folded_op = Operator(stiffness, mass_matrix, "cotan", mass, "neumann", constrained,
                         {"intrinsic": "double"})
    return folded_op, sp.vstack(grads).tocsr(), np.concatenate(areas)


def _usable_times(op: Operator, poisson: GroundedLaplacian, iterations: int = 3):
    """``(1/λ_max, 1e8/λ₂)``: ``λ_max ≤ max_i 2 L_ii / B_ii`` (Gershgorin, lumped row sums of
    B) and ``λ₂`` from the Rayleigh quotient after ``iterations`` inverse iterations
    ``x ← G B x`` (G the Green's function, constants removed), an upper bound on ``λ₂``
    within a few percent."""
    free = ~op.constrained
    diag, mass = op.stiffness.diagonal(), np.asarray(op.mass.sum(axis=1)).ravel()
    lam_max = float(np.max(2.0 * diag[free] / mass[free]))
    x = np.random.default_rng(0).standard_normal(op.n)
    for _ in range(iterations):
        x = poisson.green(op.mass @ x)
        x /= np.sqrt(max(x @ (op.mass @ x), 1e-300))
    lam2 = float(x @ (op.stiffness @ x)) / max(float(x @ (op.mass @ x)), 1e-300)
    return 1.0 / lam_max, 1e8 / max(lam2, 1e-300)


def heat_geodesic(mesh: Mesh, sources, t: float | None = None, m: float = 1.0,
                  mass: str = "lumped", boundary: str = "neumann",
                  robust: bool = False, intrinsic: bool = True, *,
                  backend: str = "auto") -> np.ndarray:
    """One-shot heat-method distances to the nearest source (see
    :class:`HeatGeodesicSolver`, which reuses its factorizations for many queries).

    Parameters
    ----------
    mesh : Mesh
        The surface.
    sources : int or sequence of int
        Source vertices (the distance is to the nearest).
    t, m, mass, boundary, robust, intrinsic, backend
        As in :class:`HeatGeodesicSolver`: the heat time (default ``m h²``), its factor,
        the mass kind, the boundary condition of the heat step (``"neumann"`` default),
        the tufted heat step only, the intrinsic Delaunay triangulation (default), and the
        Cholesky backend (``"auto"``: the fastest to factorize).

    Returns
    -------
    (n,) float array
        Distances, 0 at the sources, in the mesh's units.

    Raises
    ------
    SourceError
        a source out of range, unreferenced or on a Dirichlet boundary.
    HeatTimeError
        a heat time at which the computed heat underflows or has no gradient left.
    ValueError
        an unknown ``mass`` or ``boundary``.
    """
    return HeatGeodesicSolver(mesh, t=t, m=m, mass=mass, boundary=boundary,
                              robust=robust, intrinsic=intrinsic, backend=backend)(sources)


def varadhan_distance(source, p, t: float, normalize: bool = False) -> np.ndarray:
    """Varadhan's distance ``√(−4t log K_t(p, ·))`` from vertex ``p`` (Varadhan 1967).

    It tends to the geodesic distance as ``t → 0`` with an error ``O(t log t / d)`` from the
    kernel's ``(4πt)⁻¹`` prefactor; ``normalize=True`` divides by ``K_t(p, p)`` first, which
    removes that prefactor (and gives 0 at p; a ratio above 1 counts as distance 0).
    On a mesh the heat kernel is only resolved for ``t`` above about ``h²``.

    ``source`` is a :class:`~specgeo.spectrum.Basis` (truncated heat kernel — needs the
    eigenpairs up to ``λ ≫ d²/(4t²)`` to resolve a distance d) or an
    :class:`~specgeo.operators.Operator` (spectrum-free rational heat,
    :func:`specgeo.kernels.rational.rational_heat`).  Where the evaluated kernel is not
    positive (underflow far from p, truncation ringing) the distance is ``inf`` and a
    :class:`~specgeo.errors.SpecgeoWarning` says how often.

    Parameters
    ----------
    source : Basis or Operator
        The truncated spectrum, or the operator for the spectrum-free heat kernel.
    p : int
        The vertex the distances are measured from.
    t : float
        The heat time (> 0; units of length²).
    normalize : bool
        Divide the kernel by ``K_t(p, p)`` first.

    Returns
    -------
    (n,) float array
        Distances (``inf`` where the kernel is not positive).
    """
    if not isinstance(source, (Basis, Operator)):
        raise TypeError(f"source must be a Basis or an Operator, got {type(source).__name__}")
    if not (np.isfinite(t) and t > 0):
        raise ValueError(f"t must be finite and positive, got {t}")
    if np.ndim(p) != 0 or np.asarray(p).dtype.kind not in "iu":
        raise ValueError(f"p must be one vertex index, got {p!r}")
    if not 0 <= p < source.n:
        raise IndexError(f"vertex {p} out of range [0, {source.n})")
    check_free(source, p, "p")
    if isinstance(source, Basis):
        k = truncated.kernel_rows(source, heat(t), int(p))
    else:
        from ..kernels import rational  # lazily: the spectrum-free heat lives there

        k = rational.rational_heat(source, dirac_solver(source)([int(p)])[:, 0], t)
    if normalize:
        if not k[p] > 0:
            raise ValueError(f"K_t(p, p) = {k[p]:.3g} is not positive: t = {t} is not resolved")
        k = k / k[p]
    positive = k > 0
    if not positive.all():
        warnings.warn(f"heat kernel K_t(p, ·) is not positive at {int((~positive).sum())} "
                      "vertices (underflow or truncation): their distance is inf",
                      SpecgeoWarning, stacklevel=2)
    logk = np.log(np.where(positive, k, 1.0))
    return np.where(positive, np.sqrt(np.maximum(-4.0 * t * logk, 0.0)), np.inf)
