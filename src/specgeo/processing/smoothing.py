"""Laplacian smoothing of a shape's coordinates (references §7; [Tutorial] "Laplacian
smoothing"; Taubin 1995; Desbrun, Meyer, Schröder & Barr 1999).

* **explicit** ``V_t = S V_{t−1}``, ``S = I − α L_n``, ``L_n = diag(L)⁻¹ L`` with ``L`` the
  umbrella (graph, ``D − A``) or the cotangent stiffness: each vertex moves the fraction α
  towards the weighted mean of its neighbours.  Stable for ``0 < α ≤ 1`` with umbrella
  weights (the spectrum of ``L_n`` lies in [0, 2]).
* **Taubin λ/μ**: explicit steps alternating ``α = λ > 0`` and ``α = μ < −λ``; the pass band
  ``k_pb = 1/λ + 1/μ`` keeps low frequencies (and the volume) nearly untouched.
* **implicit** ``(B + tL) V' = B V`` (backward Euler of the heat flow): unconditionally
  stable, each harmonic is damped by ``1/(1 + tλ)`` for any step ``t``.
* **diffusion** ``V(t) = exp(−t L̃) V`` (the exact heat flow; Krylov, or a basis), with the
  scale ``t`` chosen automatically at the corner of the residual/energy curve
  (references §4) when not given.

Boundaries: ``boundary="fixed"`` (the default of the explicit, Taubin and implicit
smoothers) keeps the boundary vertices where they are — a Dirichlet condition on the
coordinates; ``"free"`` smooths them with the natural (Neumann) condition, so an open
boundary shrinks inwards.  Diffusion smoothing is always Neumann (``"free"``).  On a closed
mesh there is no boundary and both give the same result.

Shrinkage: every smoother but Taubin's shrinks a closed surface; ``preserve_volume=True``
rescales the result about its centroid to the input volume after each step (Desbrun et al.
1999, §5.3).  :func:`curvature_noise` and :func:`volume` are the measures used to test it.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .._deprecation import deprecated_signature
from ..errors import InputError, MeshError
from ..filters import heat
from ..kernels.heat import optimal_diffusion_scale
from ..kernels.heat_solver import ImplicitHeatStep
from ..kernels.krylov import krylov_heat
from ..mesh.core import Mesh
from ..operators.base import Operator
from ..operators.cotangent import cotan_laplacian, cotan_stiffness
from ..operators.graph import graph_laplacian
from ..spectrum import Basis
from ._common import check_k
from .filtering import filter_coordinates

WEIGHTS = ("umbrella", "cotan")
BOUNDARIES = ("fixed", "free")


def _mesh(mesh) -> Mesh:
    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a Mesh, got {type(mesh).__name__}")
    return mesh


def volume(mesh: Mesh) -> float:
    """Signed volume ``Σ_f det(v₀, v₁, v₂)/6`` enclosed by a closed, consistently oriented
    mesh (positive for outward normals).

    Parameters
    ----------
    mesh : Mesh
        A closed, consistently oriented triangle mesh (on an open one the sum is the
        volume of the cone from the origin, not an enclosed volume).

    Returns
    -------
    float
        The volume, in cubed mesh units.

    Raises
    ------
    TypeError
        ``mesh`` is not a :class:`~specgeo.mesh.Mesh`.
    """
    return _signed_volume(_mesh(mesh).vertices, mesh.faces)


def _signed_volume(vertices, faces) -> float:
    v = vertices[faces]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def mean_curvature(mesh: Mesh) -> np.ndarray:
    """Unsigned mean curvature ``|H| = ‖B⁻¹ L X‖ / 2`` per vertex (cotangent stiffness,
    mixed Voronoi mass; M. Meyer, M. Desbrun, P. Schröder, A. H. Barr, *Discrete
    differential-geometry operators for triangulated 2-manifolds*, VisMath 2003); 1/r on a
    sphere of radius r.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh.

    Returns
    -------
    numpy.ndarray, shape (n,)
        ``|H|`` per vertex, in inverse mesh units (meaningless on boundary vertices, where
        ``L X`` also holds the boundary's geodesic curvature).
    """
    op = cotan_laplacian(_mesh(mesh), mass="voronoi")
    hn = (op.stiffness @ mesh.vertices) / np.maximum(op.mass.diagonal(), 1e-300)[:, None]
    return 0.5 * np.linalg.norm(hn, axis=1)


def curvature_noise(mesh: Mesh) -> float:
    """Relative spread of the mean curvature: the area-weighted standard deviation of |H|
    over its area-weighted mean (interior vertices).  0 for an ideal sphere; noise raises it.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh (its boundary vertices get weight 0).

    Returns
    -------
    float
        ``std_w(|H|) / mean_w(|H|)``, dimensionless, with the Voronoi areas as weights.
    """
    h = mean_curvature(mesh)
    w = cotan_laplacian(mesh, mass="voronoi").mass.diagonal().copy()
    w[mesh.boundary_vertices] = 0.0
    mean = np.average(h, weights=w)
    return float(np.sqrt(np.average((h - mean) ** 2, weights=w)) / mean)


def _check(mesh, boundary, preserve_volume):
    _mesh(mesh)
    if boundary not in BOUNDARIES:
        raise InputError(f"boundary must be one of {BOUNDARIES}, got {boundary!r}")
    if preserve_volume and len(mesh.boundary_vertices):
        raise InputError("preserve_volume needs a closed mesh; this one has "
                         f"{len(mesh.boundary_vertices)} boundary vertices")
    return volume(mesh) if preserve_volume else None


def _rescale(v: np.ndarray, faces, vol0) -> np.ndarray:
    if vol0 is None:
        return v
    vol = _signed_volume(v, faces)
    if not vol * vol0 > 0:
        raise InputError("the smoothed surface has collapsed (volume of the wrong sign); "
                         "use a smaller step")
    c = v.mean(axis=0)
    return c + (v - c) * (vol0 / vol) ** (1.0 / 3.0)


def _normalized_laplacian(mesh: Mesh, weights: str) -> sp.csr_matrix:
    """``L_n = diag(L)⁻¹ L`` for umbrella or cotangent weights."""
    if weights not in WEIGHTS:
        raise InputError(f"weights must be one of {WEIGHTS}, got {weights!r}")
    L = graph_laplacian(mesh).stiffness if weights == "umbrella" else cotan_stiffness(mesh)
    d = L.diagonal()
    if np.any(d[mesh.referenced] <= 0):
        raise MeshError("a vertex has a non-positive Laplacian diagonal (degenerate faces?)")
    return sp.diags(np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0), 0.0)) @ L


def _steps(mesh, alphas, weights, boundary, preserve_volume):
    vol0 = _check(mesh, boundary, preserve_volume)
    Ln = _normalized_laplacian(mesh, weights)
    if boundary == "fixed" and len(mesh.boundary_vertices):
        keep = np.ones(mesh.n_vertices)
        keep[mesh.boundary_vertices] = 0.0
        Ln = sp.diags(keep) @ Ln
    v = np.array(mesh.vertices)
    for a in alphas:
        v = _rescale(v - a * (Ln @ v), mesh.faces, vol0)
    return Mesh(v, mesh.faces)


@deprecated_signature(keyword_only=("alpha", "iterations"))
def laplacian_smoothing(mesh: Mesh, *, alpha: float = 0.5, iterations: int = 1,
                        weights: str = "umbrella", boundary: str = "fixed",
                        preserve_volume: bool = False) -> Mesh:
    """Explicit smoothing ``V ← (I − α L_n) V``, ``L_n = diag(L)⁻¹ L``, ``iterations`` times
    (module docstring; G. Taubin, *A signal processing approach to fair surface design*,
    SIGGRAPH 1995).

    Parameters
    ----------
    mesh : Mesh
        The shape to smooth.
    alpha : float, default 0.5
        Step in (0, 1]: the fraction each vertex moves towards the weighted mean of its
        neighbours.
    iterations : int, default 1
        Number of steps, ≥ 1.
    weights : {"umbrella", "cotan"}, default "umbrella"
        The stiffness ``L``: graph ``D − A`` or cotangent.
    boundary : {"fixed", "free"}, default "fixed"
        Keep the boundary vertices in place (Dirichlet) or smooth them too (Neumann).
    preserve_volume : bool, default False
        Rescale about the centroid to the input volume after each step (closed meshes).

    Returns
    -------
    Mesh
        The smoothed mesh (same faces).

    Raises
    ------
    TypeError
        ``mesh`` is not a Mesh.
    InputError
        ``alpha``, ``iterations``, ``weights`` or ``boundary`` out of range, or
        ``preserve_volume`` on an open mesh, or a step that turns the volume's sign.
    MeshError
        A vertex with a non-positive Laplacian diagonal (degenerate faces).
    """
    if not (np.isfinite(alpha) and 0 < alpha <= 1):
        raise InputError(f"alpha must be in (0, 1], got {alpha}")
    return _steps(mesh, [alpha] * check_k(iterations, "iterations"), weights, boundary,
                  preserve_volume)


@deprecated_signature(keyword_only=("lam", "mu", "iterations"))
def taubin_smoothing(mesh: Mesh, *, lam: float = 0.5, mu: float = -0.53, iterations: int = 10,
                     weights: str = "umbrella", boundary: str = "fixed") -> Mesh:
    """Taubin's λ/μ smoothing: ``iterations`` pairs of explicit steps with α = λ then α = μ
    (``0 < λ < −μ``; pass band ``k_pb = 1/λ + 1/μ``, 0.113 for the defaults; G. Taubin, *A
    signal processing approach to fair surface design*, SIGGRAPH 1995).

    Parameters
    ----------
    mesh : Mesh
        The shape to smooth.
    lam : float, default 0.5
        The shrinking step λ, in (0, 1].
    mu : float, default -0.53
        The inflating step μ, in [−1, −λ).
    iterations : int, default 10
        Number of λ/μ pairs, ≥ 1.
    weights : {"umbrella", "cotan"}, default "umbrella"
        The stiffness ``L``: graph ``D − A`` or cotangent.
    boundary : {"fixed", "free"}, default "fixed"
        Keep the boundary vertices in place (Dirichlet) or smooth them too (Neumann).

    Returns
    -------
    Mesh
        The smoothed mesh (same faces).

    Raises
    ------
    TypeError
        ``mesh`` is not a Mesh.
    InputError
        ``lam``, ``mu``, ``iterations``, ``weights`` or ``boundary`` out of range.
    MeshError
        A vertex with a non-positive Laplacian diagonal (degenerate faces).
    """
    if not (0 < lam <= 1 and -1 <= mu < -lam):
        raise InputError(f"need 0 < lam ≤ 1 and -1 ≤ mu < -lam, got lam={lam}, mu={mu}")
    return _steps(mesh, [lam, mu] * check_k(iterations, "iterations"), weights, boundary, False)


@deprecated_signature(keyword_only=("iterations",))
def implicit_smoothing(mesh: Mesh, t: float, *, iterations: int = 1, op: Operator | None = None,
                       rebuild: bool = False, boundary: str = "fixed",
                       preserve_volume: bool = False) -> Mesh:
    """Implicit (backward Euler) smoothing ``(B + tL) V' = B V``, ``iterations`` times.

    Stable for any ``t > 0``, each harmonic damped by ``1/(1 + tλ)`` per step (M. Desbrun,
    M. Meyer, P. Schröder, A. H. Barr, *Implicit fairing of irregular meshes using diffusion
    and curvature flow*, SIGGRAPH 1999): a closed shape tends to its centroid as t → ∞.
    Without ``rebuild`` the factorization of ``B + tL`` is made once for all iterations
    (:class:`~specgeo.kernels.heat_solver.ImplicitHeatStep`).

    Parameters
    ----------
    mesh : Mesh
        The shape to smooth.
    t : float
        The time step, finite and > 0, in squared mesh units.
    iterations : int, default 1
        Number of steps, ≥ 1.
    op : Operator, optional
        The operator (L, B); default the cotangent Laplacian with lumped mass.
    rebuild : bool, default False
        Rebuild the cotangent operator from the current shape before each step (a discrete
        mean-curvature flow); excludes ``op``.
    boundary : {"fixed", "free"}, default "fixed"
        Keep the boundary vertices in place (Dirichlet) or smooth them too (Neumann).
    preserve_volume : bool, default False
        Rescale about the centroid to the input volume after each step (closed meshes).

    Returns
    -------
    Mesh
        The smoothed mesh (same faces).

    Raises
    ------
    TypeError
        ``mesh`` is not a Mesh.
    InputError
        ``t`` or ``iterations`` out of range, ``op`` with ``rebuild=True``, an ``op`` of
        another vertex count, ``preserve_volume`` on an open mesh, or a collapsed volume.
    """
    if not (np.isfinite(t) and t > 0):
        raise InputError(f"t must be finite and positive, got {t}")
    if rebuild and op is not None:
        raise InputError("rebuild=True builds the operator itself; do not pass op")
    vol0 = _check(mesh, boundary, preserve_volume)
    fixed = mesh.boundary_vertices if boundary == "fixed" else np.zeros(0, np.int64)
    free = np.setdiff1d(np.flatnonzero(mesh.referenced), fixed)
    v = np.array(mesh.vertices)
    step = None
    for _ in range(check_k(iterations, "iterations")):
        if step is None or rebuild:
            current = op if op is not None and not rebuild else \
                cotan_laplacian(Mesh(v.copy(), mesh.faces), mass="lumped")
            if current.n != mesh.n_vertices:
                raise InputError(f"op has {current.n} vertices, the mesh {mesh.n_vertices}")
            step = ImplicitHeatStep(current.stiffness, current.mass, t, free)
        v = _rescale(step(v), mesh.faces, vol0)
    return Mesh(v, mesh.faces)


def diffusion_smoothing(mesh: Mesh, t: float | None = None, *, op: Operator | None = None,
                        basis: Basis | None = None, times=None,
                        preserve_volume: bool = False) -> Mesh:
    """Heat-diffusion smoothing ``V(t) = exp(−t L̃) V`` (Neumann boundary).

    Evaluated on ``basis`` when given (truncated, the band beyond it damped by
    ``e^{−tλ_k}``), else spectrum-free by Krylov projection on ``op`` (default: cotangent
    Laplacian, FEM mass).  ``t=None`` picks the scale at the corner of the residual/energy
    curve over ``times`` (:func:`specgeo.kernels.heat.optimal_diffusion_scale`).

    Parameters
    ----------
    mesh : Mesh
        The shape to smooth.
    t : float, optional
        The diffusion time, finite and > 0, in squared mesh units; default the corner of
        the residual/energy curve.
    op : Operator, optional
        The operator for the Krylov evaluation (ignored when ``basis`` is given).
    basis : Basis, optional
        Evaluate on this eigenbasis instead (truncated filter ``e^{−tλ}``).
    times : array_like, optional
        Candidate grid of the scale search when ``t`` is None (default: that of
        :func:`~specgeo.kernels.heat.optimal_diffusion_scale`).
    preserve_volume : bool, default False
        Rescale about the centroid to the input volume (closed meshes).

    Returns
    -------
    Mesh
        The smoothed mesh (same faces).

    Raises
    ------
    TypeError
        ``mesh`` is not a Mesh.
    InputError
        ``t`` not finite and positive, an operator or basis of another vertex count, or
        ``preserve_volume`` on an open mesh.
    """
    vol0 = _check(mesh, "free", preserve_volume)
    source = basis if basis is not None else (op if op is not None else cotan_laplacian(mesh))
    if source.n != mesh.n_vertices:
        raise InputError(f"operator/basis has {source.n} vertices, the mesh {mesh.n_vertices}")
    x = np.asarray(mesh.vertices)
    if t is None:
        t = optimal_diffusion_scale(source, x, times=times)[0]
    if not (np.isfinite(t) and t > 0):
        raise InputError(f"t must be finite and positive, got {t}")
    if basis is not None:
        v = filter_coordinates(basis, heat(t), x)
    else:
        v = krylov_heat(source, x, float(t))
    return Mesh(_rescale(v, mesh.faces, vol0), mesh.faces)


__all__ = ["laplacian_smoothing", "taubin_smoothing", "implicit_smoothing",
           "diffusion_smoothing", "curvature_noise", "mean_curvature", "volume", "WEIGHTS",
           "BOUNDARIES"]
