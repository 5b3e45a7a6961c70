"""Partial correspondence: a part M of a shape matched into the full shape N.

:func:`match_partial` starts by default from geodesically consistent landmarks
(:mod:`.landmarks`: the descriptor candidates of interior part samples, chosen by spectral
matching of their pairwise geodesic distances, several such sets in different regions of N,
each densified from the dense map of its landmarks' distance fields, the set kept by the
geodesic distortion of its map and the orientation of its landmark triplets) and returns that
map with its footprint on N as the region.  Descriptors alone do not find the part's region:
on SHREC'16 the energy below, started from WKS, converged to regions with lower energy than
the true one (docs/correspondence.md, partial section: mean error on the 12 SHREC'16 pairs
0.211 with PFM, 0.105 with one landmark set, 0.061 with the hypotheses and densification).
The partial functional map below stays available as ``init="pfm"`` and is the fallback where
fewer than four consistent landmarks exist.

Partial functional maps (PFM):

Rodolà, Cosmo, Bronstein, Torsello & Cremers, "Partial functional correspondence",
Computer Graphics Forum 36(1), 2017 (PFM).  The part M (a cut or holed copy of a region of
N) has fewer eigenfunctions below a given frequency than N: by Weyl's law λ_j ≈ 4πj/area, so
the part's j-th eigenfunction corresponds to the full shape's (j·A_N/A_M)-th.  A functional
map between the first k eigenfunctions of each is therefore not diagonal but **slanted**:
only

    r = #{ j ≤ k : λ_j^M ≤ λ_k^N }  ≈  k · area(M) / area(N)

of the part's eigenfunctions have an image among the full shape's first k, and the nonzero
entries of C (k_N × k_M, part → full) follow the line ``j = i·r/k`` (i a full index, j a part
index).  PFM looks for C together with a soft indicator η ∈ [0, 1]ᴺ of the region of N that M
corresponds to, minimizing

    ‖C A − Ψᵀ B_N diag(η) G‖²                      (data: probe functions, G on N, A = Φ⁺ F on M)
    + w_s ‖W ∘ C‖² + w_l ‖C Λ_M − Λ_N C‖²          (slanted-diagonal structure)
    + w_c Σ_f ‖C M_f^M − M_g^N C‖²                  (commutativity with probe multiplication)
    + μ_a (area(M) − ∫_N η)² + μ_p ∫_N ‖∇η‖         (area and perimeter of the region)

where W_ij is the distance of (i, j) from the slanted line.  The perimeter term is the total
variation of η, by the coarea formula the mean length of its level lines (the Mumford–Shah /
Chan–Vese boundary length PFM writes as ∫ ξ(η) ‖∇η‖).  The energy is minimized by
alternation: C with η fixed is a linear least-squares problem (its normal equations, k·r
unknowns); η
with C fixed is a box-constrained smooth problem (L-BFGS-B on η ∈ [0, 1], the box replacing
PFM's tanh parametrization; smoothed TV, ε = 1e-3).  PFM's orthogonality penalty on CᵀC and
its robust (L2,1) data norm are left out; the refinement does the rest:

**Partial ZoomOut** (Melzi, Ren, Rodolà, Sharma, Wonka & Ovsjanikov, "ZoomOut: spectral
upsampling for efficient shape correspondence", ACM TOG 38(6), 2019, §5 partial shapes):
alternate the point map ``T(x) = argmin_y ‖Ψ[y, :k] − Φ[x, :r(k)] C′‖`` with its
pullback ``C′ = Φ[:, :r']ᵀ B_M Ψ[T, :k']`` (C′ ≈ Cᵀ, the full → part map), growing k and
the part's size 1.5·r(k) together along the slant, the nearest neighbours taken only among the vertices of
the estimated region (η ≥ ½).

**Scale.** Both shapes are scaled by 1/√area(N) before anything is computed, so every
weight above is in scale-free units and a pair scaled by any common factor gives the same
map (up to the rounding of the scaling).  The area ratio area(M)/area(N) assumes both shapes
are in the same units — a part is a piece of the full shape, not a rescaled copy.

Descriptors: the wave kernel signature on both shapes with the full shape's energies and
normalization (so that corresponding points have equal values, not values scaled by the area
ratio), plus the constant function, whose image under C is the region's indicator.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from ..errors import InputError, PartialShapeError
from ..mesh import Mesh, partial_shape
from ..spectrum.basis import Basis
from .fmap import _multiplication
from .maps import FunctionalMap, PointMap, nearest_rows

#: a part may exceed the full shape's area by this fraction (remeshing, rounding) before
#: :func:`match_partial` refuses it; its area ratio is then taken as 1
AREA_TOLERANCE = 0.02

#: :func:`is_partial_pair` takes a pair for part → full below this area ratio
AUTO_PARTIAL_RATIO = 0.8

#: ... and, up to ``1 + AREA_TOLERANCE``, when the part's boundary is more than this many
#: times as long as the full shape's (both in units of √area): a cut or holes the full shape
#: does not have.  FAUST bodies with a hand, a plane cut or eight holes removed keep 84–92 %
#: of the area; matched as whole shapes they flipped (errors 0.17–0.40, worse than pyFM on
#: two), as parts 0.06–0.07 (docs/correspondence.md)
AUTO_PARTIAL_BOUNDARY = 2.0

#: :func:`area_ratio` refuses parts smaller than this share of the full shape: their slanted
#: rank is about ``k · ratio`` eigenfunctions (1 of 100 at this bound), too few to locate
#: them; a smaller ratio almost always means two shapes in different units
MIN_PART_RATIO = 0.01

#: the initial maps of :func:`match_partial`
INITS = ("landmarks", "pfm")

#: farthest-point sample counts of the rounds of landmark densification
#: (:func:`~specgeo.correspondence.landmarks.densify_landmarks`) in :func:`match_partial`
DENSIFY = (40, 80)

#: :func:`match_partial` prefers a later landmark hypothesis to the first only when its
#: densified map's geodesic distortion is below this fraction of the first's
SWITCH_DISTORTION = 0.8

#: full-shape eigenfunctions of the pullback of the landmark map that partial ZoomOut
#: starts from (``refine=True``)
LANDMARK_K = 10


@dataclass
class PartialMatch:
    """The result of :func:`match_partial`.

    Attributes
    ----------
    pointmap : PointMap
        part → full: ``pointmap.indices[x]`` is the full-shape vertex matched to part vertex x.
    fmap : FunctionalMap
        the final map **full → part** (k_part × k_full), the pullback of ``pointmap``.
    region : ndarray (n_full,)
        the soft indicator η ∈ [0, 1] of the region of the full shape the part covers.
    area_ratio : float
        area(part) / area(full).
    rank : int
        the slanted-diagonal rank r of the initial map (:func:`slanted_rank`).
    source_features, target_features : ndarray
        the spectral embeddings whose nearest neighbours gave the map (part:
        ``Φ[:, :r] C′``, full: ``Ψ[:, :k]``; Euclidean ``metric``), for the CMC of
        :func:`~specgeo.correspondence.evaluation.match_ranks`.
    seconds : float
    info : dict
        sizes, weights, per-iteration energies.
    """

    pointmap: PointMap
    fmap: FunctionalMap
    region: np.ndarray
    area_ratio: float
    rank: int
    source_features: np.ndarray
    target_features: np.ndarray
    metric: str = "euclidean"
    seconds: float = 0.0
    info: dict = field(default_factory=dict)


def area_ratio(part: Mesh, full: Mesh) -> float:
    """``area(part) / area(full)``, at most 1.  The two shapes must be in the same units.

    Parameters
    ----------
    part, full : Mesh
        The part and the full shape.

    Returns
    -------
    float
        The ratio, in [:data:`MIN_PART_RATIO`, 1].

    Raises
    ------
    PartialShapeError
        if the part is larger than the full shape by more than :data:`AREA_TOLERANCE`, or
        smaller than :data:`MIN_PART_RATIO` of it (different units, or too small a part).
    """
    ratio = float(part.area) / float(full.area)
    if not ratio <= 1.0 + AREA_TOLERANCE:
        raise PartialShapeError(f"the part has {ratio:.3g}× the area of the full shape; a part "
                                "must be smaller (are the two shapes swapped, or in different "
                                "units?)")
    if not ratio >= MIN_PART_RATIO:
        raise PartialShapeError(f"the part has {ratio:.3g} of the full shape's area, below "
                                f"{MIN_PART_RATIO:g}: too small to locate with spectral maps, or "
                                "the two shapes are in different units (give them in the same "
                                "units)")
    return min(ratio, 1.0)


def relative_boundary_length(mesh: Mesh) -> float:
    """The total length of the boundary edges of ``mesh`` over √area (scale-free; 0 for a
    closed surface).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh with a positive area.

    Returns
    -------
    float
        ``Σ |boundary edge| / √area``.
    """
    e = mesh.boundary_edges
    if len(e) == 0:
        return 0.0
    v = mesh.vertices
    return float(np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1).sum() / np.sqrt(mesh.area))


def is_partial_pair(part: Mesh, full: Mesh) -> bool:
    """Whether ``part`` looks like a part of ``full``: it has a boundary (a cut or a hole)
    and either its area is below :data:`AUTO_PARTIAL_RATIO` times the full shape's, or its
    area is at most ``1 +`` :data:`AREA_TOLERANCE` times it and its boundary is more than
    :data:`AUTO_PARTIAL_BOUNDARY` times as long (:func:`relative_boundary_length`).

    Both shapes must be in the same units: a whole shape in smaller units also has a small
    area ratio, but usually no boundary.  Two open scans of one shape (boundaries of similar
    length) are matched as whole shapes.

    Parameters
    ----------
    part, full : Mesh
        The source and target of a match.

    Returns
    -------
    bool
    """
    part_boundary = relative_boundary_length(part)
    if part_boundary == 0.0:
        return False
    ratio = part.area / full.area
    return bool(ratio < AUTO_PARTIAL_RATIO or (
        ratio <= 1 + AREA_TOLERANCE
        and part_boundary > AUTO_PARTIAL_BOUNDARY * relative_boundary_length(full)))


def slanted_rank(part_eigenvalues, full_eigenvalues, k: int) -> int:
    """The slope numerator r of PFM: how many of the part's eigenvalues lie at or below the
    full shape's k-th, ``r = #{j : λ_j^M ≤ λ_k^N}`` (≈ k·area(M)/area(N) by Weyl's law).

    Parameters
    ----------
    part_eigenvalues, full_eigenvalues : array_like
        ascending eigenvalues of the part M and the full shape N, in the same units.
    k : int
        number of the full shape's eigenvalues considered (1 ≤ k ≤ len(full_eigenvalues)).

    Returns
    -------
    int, at least 1 and at most ``len(part_eigenvalues)``.
    """
    lm = np.asarray(part_eigenvalues, dtype=np.float64)
    ln = np.asarray(full_eigenvalues, dtype=np.float64)
    if not 1 <= k <= len(ln):
        raise InputError(f"k = {k} must be in [1, {len(ln)}]")
    return int(min(max(1, np.searchsorted(lm, ln[k - 1] * (1 + 1e-12), side="right")), len(lm)))


def slanted_weights(k_full: int, k_part: int, r: int) -> np.ndarray:
    """PFM's mask W (k_full × k_part): the distance of entry (i, j) from the line through the
    origin with slope r/k_full, ``|i·r − j·k_full| / √(r² + k_full²)``, divided by its
    largest value (0 on the slanted diagonal, 1 at the farthest entry)."""
    i, j = np.meshgrid(np.arange(k_full), np.arange(k_part), indexing="ij")
    w = np.abs(i * r - j * k_full) / np.hypot(r, k_full)
    return w / max(w.max(), 1e-300)


def _normalized(mesh: Mesh, scale: float) -> Mesh:
    return Mesh(mesh.vertices * scale, mesh.faces)


def _probes(part: Basis, full: Basis, n_energies: int):
    """WKS of both shapes on the full shape's energies and normalization (so that
    corresponding points have equal values, not values scaled by the area ratio), plus the
    constant function; each column divided by its L² norm on the full shape."""
    from ..descriptors import wks_energies
    from ..descriptors.filter_bank import spectral_descriptor
    from ..filters import wave

    energies, sigma = wks_energies(full.eigenvalues, n_energies)
    g = wave(energies, sigma)
    norm = g(full.eigenvalues).sum(axis=0)
    dm = np.hstack([spectral_descriptor(part, g) / norm, np.ones((part.n, 1))])
    dn = np.hstack([spectral_descriptor(full, g) / norm, np.ones((full.n, 1))])
    scale = np.sqrt(np.einsum("nq,nq->q", dn, full.mass @ dn))
    return dm / scale, dn / scale


def _fit_map(A, B, penalty, Mx, My, commutativity_weight: float) -> np.ndarray:
    """argmin_C ‖C A − B‖² + Σ_ij P_ij C_ij² + w_c Σ_c ‖C M_c^x − M_c^y C‖² for the (k × r)
    map C, by its normal equations (row-major vec C: vec(C M) = (I ⊗ M) vec C and
    vec(N C) = (N ⊗ I) vec C for symmetric M, N, as in :mod:`.fmap`)."""
    k, r = penalty.shape
    H = (np.kron(np.eye(k), A @ A.T) + np.diag(penalty.ravel())
         + commutativity_weight * (np.kron(np.eye(k), np.einsum("cij,cjk->ik", Mx, Mx))
                                   + np.kron(np.einsum("cij,cjk->ik", My, My), np.eye(r))
                                   - 2 * sum(np.kron(n, m) for n, m in zip(My, Mx))))
    return np.linalg.solve(H, (B @ A.T).ravel()).reshape(k, r)


class _RegionEnergy:
    """η ↦ data + area + perimeter energy of PFM with C fixed, and its gradient."""

    def __init__(self, full_mesh: Mesh, full: Basis, k: int, probes_full, part_area: float,
                 area_weight: float, perimeter_weight: float, eps: float = 1e-3):
        from ..distances.heat_geodesic import face_gradient

        self.psi = full.eigenvectors[:, :k]
        self.bpsi = full.mass @ self.psi                   # B Ψ (n, k)
        self.g = probes_full
        self.areas = np.asarray(full.mass.sum(axis=1)).ravel()
        self.grad = face_gradient(full_mesh)
        self.face_area = np.repeat(full_mesh.face_areas, 2)
        self.part_area, self.mu_a, self.mu_p, self.eps = part_area, area_weight, perimeter_weight, eps
        self.target = None

    def __call__(self, eta):
        resid = self.target - self.bpsi.T @ (eta[:, None] * self.g)       # (k, q)
        data = float((resid ** 2).sum())
        d_data = -2.0 * np.einsum("nq,nq->n", self.bpsi @ resid, self.g)
        gap = self.part_area - self.areas @ eta
        gv = (self.grad @ eta).reshape(-1, 2)
        norm = np.sqrt((gv ** 2).sum(axis=1) + self.eps ** 2)
        tv = float(self.face_area[::2] @ norm)
        flux = (self.face_area.reshape(-1, 2) * gv / norm[:, None]).ravel()
        energy = data + self.mu_a * gap ** 2 + self.mu_p * tv
        return energy, d_data - 2.0 * self.mu_a * gap * self.areas + self.mu_p * (self.grad.T @ flux)


def _descriptor_region(probes_part, probes_full, areas, part_area: float) -> np.ndarray:
    """Initial indicator: the full-shape vertices whose descriptors are nearest to some part
    descriptor, as many as make up the part's area."""
    idx = nearest_rows(probes_full, probes_part)
    dist = np.linalg.norm(probes_full - probes_part[idx], axis=1)
    order = np.argsort(dist)
    inside = order[:np.searchsorted(np.cumsum(areas[order]), part_area) + 1]
    eta = np.zeros(len(areas))
    eta[inside] = 1.0
    return eta


def _pointmap(part: Basis, full: Basis, C_fp: np.ndarray, candidates) -> PointMap:
    """part → full: ``T(x) = argmin_{y ∈ candidates} ‖Ψ[y, :k] − Φ[x, :r] C′‖`` for the
    (r × k) map C′ full → part."""
    r, k = C_fp.shape
    images = part.eigenvectors[:, :r] @ C_fp
    near = nearest_rows(images, full.eigenvectors[candidates, :k])
    return PointMap(candidates[near], full.n)


def partial_functional_map(part: Basis, full: Basis, full_mesh: Mesh, probes_part,
                           probes_full, k: int = 30, *, iterations: int = 5,
                           slant_weight: float = 1.0, laplacian_weight: float = 1e-2,
                           commutativity_weight: float = 1e-1, n_commutativity: int = 16,
                           area_weight: float = 10.0, perimeter_weight: float = 1e-2,
                           region=None) -> tuple[np.ndarray, np.ndarray, list]:
    """PFM's alternation (module docstring): the map C part → full (k × r, r the slanted
    rank of k) and the soft region η on the full shape.

    Parameters
    ----------
    part, full : Basis
        eigenbases of the part and the full shape, in units where area(full) = 1.
    full_mesh : Mesh
        the full shape in the same units (for the perimeter term).
    probes_part, probes_full : ndarray (n_part, q), (n_full, q)
        corresponding probe functions (descriptors) on both shapes.
    k : int
        eigenfunctions of the full shape.
    iterations : int
        C / η alternations.
    slant_weight, laplacian_weight, area_weight, perimeter_weight : float
        the weights of the module docstring's energy.
    region : ndarray (n_full,), optional
        initial η (default: the descriptor-nearest vertices, as much area as the part).

    Returns
    -------
    (C (k, r), η (n_full,), energies after each alternation)
    """
    ratio = float(part.mass.sum() / full.mass.sum())
    r = slanted_rank(part.eigenvalues, full.eigenvalues, k)
    A = part.project(probes_part)[:r]                                      # (r, q)
    lam = max(full.eigenvalues[k - 1], 1e-300)
    R2 = (full.eigenvalues[:k, None] - part.eigenvalues[None, :r]) ** 2 / lam ** 2
    penalty = slant_weight * slanted_weights(k, r, r) ** 2 + laplacian_weight * R2
    cols = np.unique(np.linspace(0, probes_part.shape[1] - 2, n_commutativity).astype(int))
    Mx = _multiplication(part, part.eigenvectors[:, :r], probes_part[:, cols])
    My = _multiplication(full, full.eigenvectors[:, :k], probes_full[:, cols])
    energy = _RegionEnergy(full_mesh, full, k, probes_full, ratio, area_weight, perimeter_weight)
    eta = (_descriptor_region(probes_part, probes_full, energy.areas, ratio) if region is None
           else np.clip(np.asarray(region, dtype=np.float64), 0.0, 1.0))
    history = []
    for _ in range(iterations):
        B = full.eigenvectors[:, :k].T @ (full.mass @ (eta[:, None] * probes_full))
        C = _fit_map(A, B, penalty, Mx, My, commutativity_weight)
        energy.target = C @ A
        res = minimize(energy, eta, jac=True, method="L-BFGS-B",
                       bounds=[(0.0, 1.0)] * full.n, options={"maxiter": 200})
        eta = res.x
        history.append(float(res.fun))
    return C, eta, history


def partial_zoomout(fmap, part: Basis, full: Basis, k_final: int, step: int = 5,
                    candidates=None, oversampling: float = 1.5) -> tuple[FunctionalMap, PointMap]:
    """Partial ZoomOut (Melzi et al. 2019, §5): from a map full → part ``fmap`` ((r, k)
    matrix), alternate the point map part → full and its pullback, growing the full shape's
    k by ``step`` up to ``k_final`` and the part's size along the slant,
    r(k) = :func:`slanted_rank`.

    Parameters
    ----------
    fmap : FunctionalMap or ndarray (r, k)
        the initial map full → part.
    part, full : Basis
    k_final : int
    step : int
    candidates : array of full-shape vertex indices, optional
        the vertices the part may map to (default all).
    oversampling : float
        the pullback uses ``oversampling · r(k)`` of the part's eigenfunctions: the
        restrictions of the full shape's first k eigenfunctions to the part are not
        band-limited to its first r(k) (the cut adds higher frequencies), and a point map's
        pullback needs no truncation to stay well posed (on a FAUST cut with the true initial
        map: mean error 0.054 at 1×, 0.023 at 1.6×).

    Returns
    -------
    (FunctionalMap full → part, PointMap part → full)
    """
    C = fmap.C if isinstance(fmap, FunctionalMap) else np.asarray(fmap, dtype=np.float64)
    k0 = C.shape[1]
    if not k0 <= k_final <= full.k:
        raise InputError(f"k_final must be in [{k0}, {full.k}], got {k_final}")
    cand = np.arange(full.n) if candidates is None else np.asarray(candidates, np.int64)
    T = _pointmap(part, full, C, cand)
    for kk in [*range(k0 + step, k_final, step), k_final] if k0 < k_final else []:
        C = pullback(T, part, full, kk, oversampling)
        T = _pointmap(part, full, C, cand)
    return FunctionalMap(C), T


def pullback(pointmap: PointMap, part: Basis, full: Basis, k: int,
             oversampling: float = 1.5) -> np.ndarray:
    """The functional map full → part of a point map part → full on the full shape's first
    k eigenfunctions and ``oversampling`` · r(k) of the part's (:func:`partial_zoomout`),
    ``C′ = Φ[:, :r′]ᵀ B_M Ψ[T, :k]``.

    Returns
    -------
    ndarray (r′, k)
    """
    rr = min(part.k, int(np.ceil(oversampling * slanted_rank(part.eigenvalues,
                                                              full.eigenvalues, k))))
    return part.eigenvectors[:, :rr].T @ (part.mass @ full.eigenvectors[pointmap.indices, :k])


def match_partial(part_mesh: Mesh, full_mesh: Mesh, k: int = 100, *, k_init: int = 30,
                  init: str = "landmarks", operator=None, n_energies: int = 100,
                  iterations: int = 5, slant_weight: float = 1.0, laplacian_weight: float = 1e-2,
                  area_weight: float = 10.0, perimeter_weight: float = 1e-2,
                  zoomout_step: int = 5, refine: bool = False,
                  n_hypotheses: int = 4) -> PartialMatch:
    """Dense correspondence from a part to a full shape, refined by partial ZoomOut (Melzi et
    al. 2019) from one of two initial maps:

    * ``init="landmarks"`` (default): geodesically consistent sparse matches
      (:func:`~specgeo.correspondence.landmarks.landmark_hypotheses`, spectral matching of
      descriptor candidates, up to ``n_hypotheses`` sets in different regions of the full
      shape), each densified from its own dense map in the rounds of :data:`DENSIFY`
      (:func:`~specgeo.correspondence.landmarks.densify_landmarks`,
      :func:`~specgeo.correspondence.landmarks.landmark_pointmap`); the first set is kept
      unless a later one's map has a geodesic distortion (:mod:`.map_scores`) below
      :data:`SWITCH_DISTORTION` times the first's without reversing the orientation
      (:func:`~specgeo.correspondence.orientation.landmark_orientation` ≥ 0);
      where fewer than four consistent matches exist it falls back to ``"pfm"``
      (``info["init"]`` says which ran);
    * ``init="pfm"``: the partial functional map of Rodolà et al. 2017 from descriptors (module
      docstring).

    The region is the footprint of the final map (:func:`map_footprint`) for ``"landmarks"``
    and PFM's soft indicator for ``"pfm"``.

    Parameters
    ----------
    part_mesh, full_mesh : Mesh
        the part M and the full shape N, in the same units (any common scale).
    k : int
        eigenfunctions of the full shape in the final map (the part's follow the slant).
    k_init : int
        eigenfunctions of the full shape in the PFM alternation (``"pfm"``).
    init : {"landmarks", "pfm"}
        the initial map.
    operator : callable Mesh → Operator, optional
        the Laplacian (default :func:`~specgeo.operators.cotan_laplacian`).
    n_energies : int
        WKS energies of the probe functions.
    iterations, slant_weight, laplacian_weight, area_weight, perimeter_weight
        see :func:`partial_functional_map`.
    zoomout_step : int
        growth of k per partial-ZoomOut iteration.
    refine : bool
        ``"landmarks"`` only: refine the landmark map by partial ZoomOut from its pullback on
        :data:`LANDMARK_K` eigenfunctions. Off by default: on the SHREC'16 cuts the landmark
        map is the more accurate (docs/correspondence.md).
    n_hypotheses : int
        ``"landmarks"`` only: landmark sets compared (1: the spectral-matching set alone).

    Returns
    -------
    PartialMatch

    Raises
    ------
    PartialShapeError
        if the part's area exceeds the full shape's by more than :data:`AREA_TOLERANCE`
        (the arguments are probably swapped), or a shape has too few vertices for k.
    InputError
        for an unknown ``init`` or ``k_init`` outside [3, k].
    """
    from . import landmarks as sparse

    t0 = time.perf_counter()
    if init not in INITS:
        raise InputError(f"init must be one of {INITS}, got {init!r}")
    if not 3 <= k_init <= k:
        raise InputError(f"need 3 ≤ k_init ≤ k, got k_init = {k_init}, k = {k}")
    part, full, M, N, ratio = partial_bases(part_mesh, full_mesh, k, operator)
    probes_m, probes_n = _probes(part, full, n_energies)
    areas = np.asarray(full.mass.sum(axis=1)).ravel()
    info = {"k": k, "k_init": k_init, "k_part": part.k, "init": init}
    landmarks = None
    if init == "landmarks":
        try:
            sets = sparse.landmark_hypotheses(M, N, probes_m[:, :-1], probes_n[:, :-1],
                                              n_hypotheses=n_hypotheses)
        except PartialShapeError:
            info["init"] = "pfm"
        else:
            landmarks, T, scores = _choose_landmarks(M, N, sets)
            info.update(scores)
    if landmarks is not None:
        T = PointMap(T, full.n)
        r = slanted_rank(part.eigenvalues, full.eigenvalues, k_init)
        if refine:
            fmap, T = partial_zoomout(pullback(T, part, full, LANDMARK_K, 1.0), part, full, k,
                                      zoomout_step)
        else:
            fmap = FunctionalMap(pullback(T, part, full, k))
        eta = map_footprint(N, T, 2 * M.mean_edge_length)
        info["n_candidates"] = full.n
    else:
        C, eta, history = partial_functional_map(
            part, full, N, probes_m, probes_n, k_init, iterations=iterations,
            slant_weight=slant_weight, laplacian_weight=laplacian_weight,
            area_weight=area_weight, perimeter_weight=perimeter_weight)
        r = C.shape[1]
        candidates = np.flatnonzero(eta >= 0.5)
        if len(candidates) < k:
            candidates = np.arange(full.n)
        fmap, T = partial_zoomout(C.T, part, full, k, zoomout_step, candidates)
        info.update(energies=history, n_candidates=len(candidates))
    info.update(rank_final=fmap.k_target, region_area=float(areas @ eta))
    features = (part.eigenvectors[:, :fmap.k_target] @ fmap.C,
                full.eigenvectors[:, :fmap.k_source])
    return PartialMatch(T, fmap, eta, ratio, r, *features,
                        seconds=time.perf_counter() - t0, info=info)


def _choose_landmarks(part: Mesh, full: Mesh, sets):
    """The landmarks of :func:`match_partial` and their dense map: each set of ``sets`` is
    densified from its own map (the rounds of :data:`DENSIFY`) and the first is kept unless
    another one's map has a geodesic distortion (:func:`~.map_scores.geodesic_distortion`)
    below :data:`SWITCH_DISTORTION` times the first's and its sparse matches do not reverse
    the orientation (:func:`~.orientation.landmark_orientation` ≥ 0); then the one of lowest
    distortion among those.  A margin, not the bare minimum, because a left–right flip is as
    isometric as the true map and the orientation agreement of a few landmarks is noisy.

    Measured on the 18 benchmark pairs with 4 sets (docs/correspondence.md): SHREC'16
    ``cuts_michael_1`` switches to its second set (distortion 0.057 against 0.148; mean
    error 0.287 → 0.035) and FAUST ``ball 000→024`` to its second (0.065 against 0.099;
    0.269 → 0.062); the first set has the lowest distortion on 14 pairs, and on FAUST
    ``plane 024→000`` the mirrored second set is within 2 % of it (0.055 against 0.056).

    Returns
    -------
    (Landmarks, ndarray (n_part,) map, dict of scores for ``info``)
    """
    from .landmarks import densify_landmarks, landmark_pointmap
    from .map_scores import geodesic_distortion
    from .orientation import landmark_orientation
    from .sampling import farthest_point_samples

    samples = farthest_point_samples(part.vertices, 100)
    dense, maps = [], []
    for landmarks in sets:
        T = landmark_pointmap(landmarks)
        for count in DENSIFY:
            landmarks = densify_landmarks(part, full, landmarks, T, count=count)
            T = landmark_pointmap(landmarks)
        dense.append(landmarks)
        maps.append(T)
    distortion = [geodesic_distortion(part, full, T, samples=samples) for T in maps]
    best = 0
    for h in np.argsort(distortion):
        if h == 0 or distortion[h] >= SWITCH_DISTORTION * distortion[0]:
            break
        if landmark_orientation(part, full, sets[h]) >= 0:
            best = int(h)
            break
    scores = {"hypotheses": len(sets), "hypothesis": best, "distortion": distortion[best],
              "orientation": landmark_orientation(part, full, sets[best]),
              "landmarks": len(sets[best].part), "dense_landmarks": len(dense[best].part)}
    return dense[best], maps[best], scores


def map_footprint(full_mesh: Mesh, pointmap: PointMap, radius: float) -> np.ndarray:
    """The region of the full shape a part map covers: 1 on the full-shape vertices within
    edge-graph distance ``radius`` of an image ``pointmap.indices``, 0 elsewhere.

    Returns
    -------
    ndarray (n_full,) of float64 in {0, 1}.
    """
    from scipy.sparse.csgraph import dijkstra

    from .registration import edge_graph

    d = dijkstra(edge_graph(full_mesh), indices=np.unique(pointmap.indices), min_only=True)
    return (d <= radius).astype(np.float64)


def partial_bases(part_mesh: Mesh, full_mesh: Mesh, k: int, operator=None):
    """Both shapes scaled by 1/√area(full), and their eigenbases: k eigenpairs of the full
    shape and enough of the part's to pass the full shape's k-th eigenvalue.

    Returns
    -------
    (part Basis, full Basis, part Mesh, full Mesh, area ratio area(part)/area(full) ≤ 1)

    Raises
    ------
    PartialShapeError
        a part larger than the full shape (beyond :data:`AREA_TOLERANCE`), or too few
        vertices for k.
    """
    from ..operators import cotan_laplacian
    from ..spectrum import eigenbasis

    build = cotan_laplacian if operator is None else operator
    ratio = area_ratio(part_mesh, full_mesh)
    for name, mesh in (("part", part_mesh), ("full shape", full_mesh)):
        if mesh.n_vertices <= k + 1:
            raise PartialShapeError(f"the {name} has {mesh.n_vertices} vertices, too few for "
                                    f"k = {k} eigenfunctions")
    s = 1.0 / np.sqrt(float(full_mesh.area))
    M, N = _normalized(part_mesh, s), _normalized(full_mesh, s)
    full = eigenbasis(build(N), k)
    part_op = build(M)
    k_part = min(M.n_vertices - 2, max(k, int(np.ceil(1.6 * k * ratio)) + 10))
    part = eigenbasis(part_op, k_part)
    while part.eigenvalues[-1] < full.eigenvalues[k - 1] and k_part < M.n_vertices - 2:
        k_part = min(M.n_vertices - 2, 2 * k_part)
        part = eigenbasis(part_op, k_part)
    return part, full, M, N, min(ratio, 1.0)


def submesh(mesh: Mesh, keep) -> tuple[Mesh, np.ndarray]:
    """The part of ``mesh`` on the vertices ``keep`` (a boolean mask or indices):
    :func:`specgeo.mesh.partial_shape` (the faces whose three corners are kept), then
    its largest connected component (a cut can leave islands that no map can reach).

    Returns
    -------
    (Mesh, ndarray) — the part and, for each of its vertices, the index of that vertex in
    ``mesh`` (the identity ground truth part → full).

    Raises
    ------
    MeshError
        if the kept vertices span no face.
    """
    part, used = partial_shape(mesh, keep)
    labels = part.component_labels
    if labels.max() > 0:
        return partial_shape(mesh, used[labels == np.argmax(np.bincount(labels))])
    return part, used
