"""Spectral unions of partial shapes: the spectrum of a shape from the spectra of its parts,
then the parts localized on a full template and joined.

Moschella, Melzi, Cosmo, Maggioli, Litany, Ovsjanikov, Guibas & Rodolà, "Learning Spectral
Unions of Partial Deformable 3D Shapes", Computer Graphics Forum 41(2) (Eurographics), 2022,
learn the map from the eigenvalues of several partial views to the eigenvalues of their
union with a network.  Here the union spectrum is estimated without learning, by
**Dirichlet–Neumann bracketing** (Courant & Hilbert, "Methods of Mathematical Physics" I,
ch. VI §4, 1953).  If the parts P_1 … P_p tile the union U (they cover it and meet only
along their cuts), then for every λ the counting functions N(λ) = #{j : λ_j ≤ λ} obey

    Σ_i N_i^D(λ)  ≤  N_U(λ)  ≤  Σ_i N_i^N(λ),

with N_i^D, N_i^N those of the part under the Dirichlet and the Neumann condition on its
cut, i.e. the sorted merged Dirichlet spectra of the parts are upper bounds on the union's
eigenvalues and the merged Neumann spectra lower bounds (``upper``, ``lower``).  The bound
holds for the discretization as well: the union's linear finite elements are the parts'
glued along the cut (Neumann side) and contain the parts' elements vanishing on the cut
(Dirichlet side), and cotangent stiffness and lumped mass add over faces.  By Weyl's
two-term law on a closed union, N_i^{N/D}(λ) ≈ A_i λ/4π ± ℓ_i √λ/4π (A_i the area, ℓ_i the
cut length), so the mean of the two bounds,

    N̂_U(λ) = ½ Σ_i (N_i^D(λ) + N_i^N(λ))   (Σ_i A_i = A_U),

cancels the cuts' boundary terms, and the estimate is λ̂_j = min{λ : N̂_U(λ) ≥ j}.  For two
mirror-image halves of a mirror-symmetric mesh this is exact: the union's eigenfunctions are
even (Neumann on each half) or odd (Dirichlet), each counted once.  Parts that overlap
rather than tile over-count the overlap (measured in docs/inverse.md: with views 9 % and
16 % larger than a 2-cell tiling of a FAUST body the error grows from 5 % to 7 % and 11 %;
rescaling N̂ by the true A_U/Σ A_i made it worse, 14 % and 16 %, as in 5 of the 8
measured cases, so it is not offered).
A part without boundary is its own union (N^D = N^N).

The union spectrum then fixes the scale of a full **template** (a shape of the same class
in any units: λ(sX) = λ(X)/s², s from the median ratio of the eigenvalues; for a
tiling the area ratio √(Σ A_i/A_T) is the alternative, the two compared in docs/inverse.md),
and each part is localized on the
scaled template by Hamiltonian spectrum alignment (Rampini et al. 2019,
:func:`~specgeo.inverse.localization.localize`) or by partial functional maps (Rodolà et
al. 2017, :func:`~specgeo.correspondence.partial.match_partial`), or both (the partial
map's region as the starting membership of the Hamiltonian refinement).  The parts are
joined on the template: each vertex goes to the part of largest membership where that
exceeds ½, which makes the regions disjoint like the parts.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import dijkstra

from ..errors import InputError, MeshError, PartialShapeError, SpectrumError
from ..mesh import Mesh

#: the localization routes of :func:`join_parts`
METHODS = ("hamiltonian", "partial_map", "both")


@dataclass(frozen=True)
class UnionSpectrum:
    """The estimated spectrum of the union of parts (:func:`union_spectrum`).

    Attributes
    ----------
    eigenvalues : ndarray (k,)
        λ̂_1 = 0 ≤ … ≤ λ̂_k, from the mean counting function of the bracketing bounds.
    lower, upper : ndarray (k,)
        the merged Neumann and Dirichlet spectra of the parts: bounds on the union's
        eigenvalues when the parts tile it.
    weyl : ndarray (k,)
        the sum-of-areas Weyl prediction 4π(j − 1)/Σ A_i (a baseline).
    area : float
        the union's area, Σ A_i (exact for a tiling).
    part_areas : ndarray (p,)
    """

    eigenvalues: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    weyl: np.ndarray
    area: float
    part_areas: np.ndarray


@dataclass(frozen=True)
class JoinedParts:
    """Parts localized on a template and joined (:func:`join_parts`).

    Attributes
    ----------
    memberships : ndarray (p, n)
        each part's membership ∈ [0, 1] on the template's vertices, localized independently.
    labels : ndarray (n,) of int
        the joined parts: the part of largest membership where it exceeds ½, else −1.
    template : Mesh
        the template scaled by ``scale`` (the shape the memberships live on).
    scale : float
        the factor that fits the template's spectrum to the union spectrum.
    union : UnionSpectrum
    method : str
    seconds : float
    """

    memberships: np.ndarray
    labels: np.ndarray
    template: Mesh
    scale: float
    union: UnionSpectrum
    method: str
    seconds: float

    @property
    def regions(self) -> np.ndarray:
        """(p, n) boolean: vertex v in part i's joined region (``labels == i``)."""
        return self.labels[None, :] == np.arange(len(self.memberships))[:, None]

    @property
    def covered(self) -> np.ndarray:
        """(n,) boolean: the template vertices some part covers (the union's region)."""
        return self.labels >= 0


def geodesic_cells(mesh: Mesh, n: int) -> np.ndarray:
    """A label per face: ``n`` geodesic Voronoi cells that tile the mesh, for cutting it
    into parts with :func:`cut_parts`.  The seeds are farthest-point samples (edge-graph
    distances, from the vertex farthest from the centroid); a vertex belongs to its nearest
    seed and a face to the cell of the majority of its corners (the first corner's on a
    three-way tie).

    Parameters
    ----------
    mesh : Mesh
        The shape to tile.
    n : int
        Number of cells.

    Returns
    -------
    (F,) int array
        The cell of each face, in 0 … n − 1.

    Raises
    ------
    InputError
        ``n`` not a positive integer or larger than the number of vertices.
    """
    if not (isinstance(n, (int, np.integer)) and 1 <= n <= mesh.n_vertices):
        raise InputError(f"n must be an integer in [1, {mesh.n_vertices}], got {n!r}")
    from ..correspondence.registration import edge_graph, farthest_points

    graph = edge_graph(mesh)
    start = int(np.argmax(np.linalg.norm(mesh.vertices - mesh.vertices.mean(0), axis=1)))
    seeds = farthest_points(mesh, n, seeds=start)
    _, _, seed_of = dijkstra(graph, indices=seeds, min_only=True, return_predecessors=True)
    cell_of_seed = np.full(mesh.n_vertices, -1, dtype=np.int64)
    cell_of_seed[seeds] = np.arange(n)
    vertex_cell = cell_of_seed[seed_of]
    corner = vertex_cell[mesh.faces]
    # a face goes to the cell of the majority of its corners (the first corner on a tie)
    return np.where(corner[:, 1] == corner[:, 2], corner[:, 1], corner[:, 0])


def cut_parts(mesh: Mesh, face_labels) -> list[tuple[Mesh, np.ndarray]]:
    """Cut ``mesh`` along the borders of the face labels: one part per label, the faces
    with that label, with for each part vertex its index in ``mesh`` (the ground truth).

    Parameters
    ----------
    mesh : Mesh
        The shape to cut.
    face_labels : (F,) int array
        A non-negative label per face (e.g. :func:`geodesic_cells`).

    Returns
    -------
    list of (Mesh, (n_i,) int array)
        Each part and the index in ``mesh`` of each of its vertices.

    Raises
    ------
    InputError
        ``face_labels`` not one non-negative integer per face.
    MeshError
        a label with no face.
    """
    labels = np.asarray(face_labels)
    if labels.shape != (mesh.n_faces,) or not np.issubdtype(labels.dtype, np.integer) \
            or (labels < 0).any():
        raise InputError(f"face_labels must be {mesh.n_faces} non-negative integers, got an "
                         f"array of shape {labels.shape} and type {labels.dtype}")
    out = []
    for label in range(int(labels.max()) + 1):
        faces = mesh.faces[labels == label]
        if len(faces) == 0:
            raise MeshError(f"label {label} has no face")
        used = np.unique(faces)
        remap = np.full(mesh.n_vertices, -1, dtype=np.int64)
        remap[used] = np.arange(len(used))
        out.append((Mesh(mesh.vertices[used], remap[faces]), used))
    return out


def _spectrum(mesh: Mesh, k: int, boundary: str, mass: str) -> np.ndarray:
    from ..operators import cotan_laplacian
    from ..spectrum import eigenbasis

    return eigenbasis(cotan_laplacian(mesh, mass=mass, boundary=boundary), k).eigenvalues


def union_spectrum(parts, k: int = 30, *, mass: str = "lumped") -> UnionSpectrum:
    """The first ``k`` eigenvalues of the union of ``parts`` by Dirichlet–Neumann
    bracketing (module docstring): λ̂_j = min{λ : ½ Σ_i (N_i^D(λ) + N_i^N(λ)) ≥ j}.

    Parameters
    ----------
    parts : sequence of Mesh
        the parts, in the same units, tiling a closed union (every boundary edge a cut).
    k : int
        eigenvalues of the union (the zero eigenvalue included).
    mass : ``"lumped"`` (default; the bracketing is then exact for the discretization too)
        or ``"fem"``.

    Returns
    -------
    UnionSpectrum

    Raises
    ------
    InputError
        no parts, a part that is not a Mesh, or ``k`` < 2.
    PartialShapeError
        a part too small for the eigenvalues the union needs.
    """
    parts = list(parts)
    if not parts or not all(isinstance(p, Mesh) for p in parts):
        raise InputError("parts must be a non-empty sequence of Mesh")
    if not (isinstance(k, (int, np.integer)) and k >= 2):
        raise InputError(f"k must be an integer ≥ 2, got {k!r}")
    areas = np.array([p.area for p in parts], dtype=np.float64)
    total = float(areas.sum())
    count = k + 10
    while True:
        neumann, dirichlet = [], []
        for i, part in enumerate(parts):
            kk = min(count, part.n_vertices - len(part.boundary_vertices) - 1)
            if kk < 2:
                raise PartialShapeError(f"part {i} has {part.n_vertices} vertices, too few")
            neumann.append(_spectrum(part, kk, "neumann", mass))
            dirichlet.append(_spectrum(part, kk, "dirichlet", mass)
                             if len(part.boundary_edges) else neumann[-1])
        merged = np.sort(np.concatenate(neumann + dirichlet))
        position = np.searchsorted(0.5 * np.arange(1, len(merged) + 1), np.arange(1, k + 1) - 1e-9)
        lower = np.sort(np.concatenate(neumann))[:k]
        upper = np.sort(np.concatenate(dirichlet))[:k]
        # every part's counting functions must be complete up to the last value used
        reach = min(min(s[-1] for s in neumann), min(s[-1] for s in dirichlet))
        if position[-1] < len(merged) and len(upper) == k and \
                max(merged[position[-1]], upper[-1]) <= reach:
            break
        if count >= max(p.n_vertices for p in parts):
            raise PartialShapeError(f"the parts have too few vertices for k = {k} union "
                                    "eigenvalues")
        count *= 2
    estimate = merged[position]
    estimate[0] = 0.0
    weyl = 4 * np.pi * np.arange(k) / total
    return UnionSpectrum(estimate, lower, upper, weyl, total, areas)


def fit_scale(eigenvalues, target) -> float:
    """The factor s that brings a shape with ``eigenvalues`` to the ``target`` spectrum,
    λ_j(sX) = λ_j(X)/s²: s = exp(½·median_j log(λ_j/μ_j)) over the positive pairs.  The
    median, not the least-squares mean, because a union estimate's lowest eigenvalues can
    be far off (docs/inverse.md; tube template, 3 parts: s within 2.4 % of the area ratio,
    the mean 5.8 %).

    Parameters
    ----------
    eigenvalues : (k,) array
        The shape's eigenvalues λ_j (zero modes included or not, as in ``target``).
    target : (k,) array
        The spectrum μ_j to reach (e.g. ``UnionSpectrum.eigenvalues``); the shorter of the
        two lengths is used.

    Returns
    -------
    float
        The factor s > 0.

    Raises
    ------
    SpectrumError
        fewer than one positive pair, or non-finite values.
    """
    lam, mu = (np.asarray(x, dtype=np.float64).ravel() for x in (eigenvalues, target))
    n = min(len(lam), len(mu))
    lam, mu = lam[:n], mu[:n]
    if not (np.isfinite(lam).all() and np.isfinite(mu).all()):
        raise SpectrumError("eigenvalues must be finite")
    use = (lam > 1e-12 * max(lam.max(initial=0), 1e-300)) & (mu > 1e-12 * max(mu.max(initial=0),
                                                                              1e-300))
    if not use.any():
        raise SpectrumError("no positive eigenvalue pair to fit a scale")
    return float(np.exp(0.5 * np.median(np.log(lam[use] / mu[use]))))


def join_parts(template: Mesh, parts, *, union: UnionSpectrum | None = None, k: int = 20,
               method: str = "hamiltonian", mass: str = "lumped", **localize_options) -> JoinedParts:
    """Localize each part on ``template`` scaled to the union spectrum, and join them
    (module docstring).

    Parameters
    ----------
    template : Mesh
        a full shape of the parts' class (the parts' own shape, another pose, another
        subject), in any units.
    parts : sequence of Mesh
        the parts, in common units.
    union : UnionSpectrum, optional
        their union spectrum (default :func:`union_spectrum` of ``parts``).
    k : int
        eigenvalues matched per part by the Hamiltonian localization.
    method : ``"hamiltonian"`` (default; Rampini et al. 2019; needs PyTorch),
        ``"partial_map"`` (Rodolà et al. 2017) or ``"both"`` (the partial map's region
        starts the Hamiltonian refinement).  Measured in docs/inverse.md: the partial map
        is slower and less accurate on these cuts.
    mass : mass matrix of the template's spectrum and of the localization.
    **localize_options
        passed to :func:`~specgeo.inverse.localization.localize` (``steps``, ``n_balls``…).

    Returns
    -------
    JoinedParts

    Raises
    ------
    InputError
        an unknown ``method``, or no parts.
    PartialShapeError
        a part larger than the scaled template.
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    t0 = time.perf_counter()
    parts = list(parts)
    union = union_spectrum(parts, max(k, 20), mass=mass) if union is None else union
    scale = fit_scale(_spectrum(template, len(union.eigenvalues), "neumann", mass),
                      union.eigenvalues)
    scaled = Mesh(template.vertices * scale, template.faces)
    memberships = np.empty((len(parts), scaled.n_vertices))
    for i, part in enumerate(parts):
        if part.area >= scaled.area:
            raise PartialShapeError(f"part {i} ({part.area:.4g}) is not smaller than the "
                                    f"template scaled to the union ({scaled.area:.4g})")
        region = None
        if method != "hamiltonian":
            from ..correspondence.partial import match_partial

            region = np.clip(match_partial(part, scaled).region, 0.0, 1.0)
        if method != "partial_map":
            from .localization import localize

            region = localize(scaled, part, k, mass=mass, init=region,
                              **localize_options).membership
        memberships[i] = region
    best = np.argmax(memberships, axis=0)
    labels = np.where(memberships.max(axis=0) > 0.5, best, -1)
    return JoinedParts(memberships, labels, scaled, scale, union, method,
                       time.perf_counter() - t0)
