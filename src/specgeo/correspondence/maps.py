"""Point maps and functional maps, and the conversions between them.

**Direction convention** (the frequent confusion in other libraries, stated once here and
repeated in every docstring):

* a :class:`PointMap` ``T: X → Y`` sends each vertex ``x`` of X to a vertex ``T(x)`` of Y;
  it is stored as ``indices`` with ``indices[x] = T(x)``;
* a :class:`FunctionalMap` ``X → Y`` transports *functions* on X to functions on Y: with
  bases Φ_X (k_X eigenfunctions) and Φ_Y (k_Y), it is the (k_Y, k_X) matrix ``C`` taking the
  coefficients of ``f`` on X to those of its image on Y (Ovsjanikov et al. 2012);
* a point map ``T: X → Y`` pulls functions back the other way, ``f ↦ f ∘ T`` from Y to X, so
  it induces the functional map **Y → X**: ``C = Φ_Xᵀ B_X Π_T Φ_Y`` (``Π_T`` the n_X × n_Y
  selection matrix of T).  Conversely a functional map ``Y → X`` yields the point map
  ``X → Y``: ``T(x) = argmin_y ‖Φ_X[x] − (A_Y/A_X)(C Φ_Y[y]ᵀ)ᵀ‖`` — the image under C of
  the delta at y must look like the delta at x (A the areas: B-orthonormal eigenfunctions
  scale as 1/√A, so C between shapes of different areas carries a factor √(A_X/A_Y)).

So ``PointMap(X→Y).to_functional(Φ_X, Φ_Y)`` is a FunctionalMap(Y→X), and
``FunctionalMap(Y→X).to_pointmap(Φ_Y, Φ_X)`` is a PointMap(X→Y): the round trip.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import IndexRangeError, InputError
from ..spectrum.basis import Basis


class PointMap:
    """A vertex map ``T: X → Y``: ``indices[x] = T(x)`` for each of the n_X source vertices.

    Parameters
    ----------
    indices : (n_X,) array_like of int
        The target vertex of each source vertex.
    n_target : int
        The number of vertices of Y (for bounds checks, inversion, coverage).

    Raises
    ------
    InputError
        If ``indices`` is not a 1-D integer array.
    IndexRangeError
        If an entry is outside ``[0, n_target)``.
    """

    def __init__(self, indices, n_target: int):
        idx = np.asarray(indices)
        if idx.ndim != 1 or (idx.size and idx.dtype.kind not in "iu"):
            raise InputError("a point map is a 1-D array of integer target indices")
        idx = idx.astype(np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= n_target):
            bad = np.flatnonzero((idx < 0) | (idx >= n_target))
            raise IndexRangeError(f"point map entry {bad[0]} = {idx[bad[0]]} is out of range "
                             f"[0, {n_target}) ({len(bad)} such entries)")
        self.indices, self.n_target = idx, int(n_target)

    @property
    def n_source(self) -> int:
        return len(self.indices)

    def __len__(self) -> int:
        return self.n_source

    def __repr__(self) -> str:
        return f"PointMap({self.n_source} → {self.n_target} vertices)"

    def __eq__(self, other) -> bool:
        return (isinstance(other, PointMap) and self.n_target == other.n_target
                and np.array_equal(self.indices, other.indices))

    @classmethod
    def identity(cls, n: int) -> PointMap:
        return cls(np.arange(n), n)

    @classmethod
    def load(cls, path, n_source: int, n_target: int) -> PointMap:
        """Read a map file: one 0-based target index per source vertex, one per line."""
        try:
            idx = np.loadtxt(path, dtype=np.float64, ndmin=1)
        except ValueError as exc:
            raise InputError(f"{path}: not a list of integer vertex indices ({exc})") from None
        if idx.ndim != 1 or len(idx) != n_source:
            raise InputError(f"{path}: {idx.size} entries for a source of {n_source} vertices")
        if not np.all(idx == np.round(idx)):
            raise InputError(f"{path}: line {np.flatnonzero(idx != np.round(idx))[0] + 1} "
                             "is not an integer")
        try:
            return cls(idx.astype(np.int64), n_target)
        except ValueError as exc:
            raise InputError(f"{path}: {exc}") from None

    def save(self, path) -> None:
        """One 0-based target index per line, written atomically."""
        from ..io_safety import atomic_write

        with atomic_write(path, "w") as fh:
            np.savetxt(fh, self.indices, fmt="%d")

    def selection_matrix(self) -> sp.csr_matrix:
        """``Π_T`` (n_X × n_Y): ``(Π_T f)(x) = f(T(x))``, the pullback of functions on Y."""
        n = self.n_source
        return sp.csr_matrix((np.ones(n), (np.arange(n), self.indices)), shape=(n, self.n_target))

    def then(self, other: PointMap) -> PointMap:
        """The composition ``other ∘ self``: X → Y → Z."""
        if other.n_source != self.n_target:
            raise InputError(f"cannot compose {self} with {other}")
        return PointMap(other.indices[self.indices], other.n_target)

    def inverse(self) -> PointMap:
        """``T⁻¹: Y → X``; defined only for a bijection."""
        if self.n_source != self.n_target or len(np.unique(self.indices)) != self.n_source:
            raise InputError(f"{self} is not a bijection and has no inverse")
        inv = np.empty(self.n_source, np.int64)
        inv[self.indices] = np.arange(self.n_source)
        return PointMap(inv, self.n_source)

    def to_functional(self, source_basis: Basis, target_basis: Basis) -> FunctionalMap:
        """The functional map **Y → X** induced by ``T: X → Y`` (pullback ``f ↦ f ∘ T``):
        ``C = Φ_Xᵀ B_X Φ_Y[T]``, a (k_X, k_Y) matrix."""
        if source_basis.n != self.n_source or target_basis.n != self.n_target:
            raise InputError(f"{self} does not fit bases of {source_basis.n} and "
                             f"{target_basis.n} vertices")
        C = source_basis.eigenvectors.T @ (source_basis.mass @ target_basis.eigenvectors[self.indices])
        return FunctionalMap(C)


class FunctionalMap:
    """A functional map ``X → Y``: the (k_Y, k_X) matrix ``C`` taking coefficients of a function
    on X (in Φ_X) to coefficients of its image on Y (in Φ_Y) (Ovsjanikov et al., "Functional
    maps: a flexible representation of maps between shapes", SIGGRAPH 2012).

    Parameters
    ----------
    C : (k_Y, k_X) array_like
        Finite.

    Raises
    ------
    InputError
        If ``C`` is not a finite 2-D matrix.
    """

    def __init__(self, C):
        C = np.asarray(C, dtype=np.float64)
        if C.ndim != 2:
            raise InputError(f"a functional map is a 2-D matrix, got shape {C.shape}")
        if not np.isfinite(C).all():
            raise InputError("functional map contains NaN or inf")
        self.C = C

    @property
    def k_source(self) -> int:
        return self.C.shape[1]

    @property
    def k_target(self) -> int:
        return self.C.shape[0]

    def __repr__(self) -> str:
        return f"FunctionalMap(k_source={self.k_source} → k_target={self.k_target})"

    def transfer(self, coefficients) -> np.ndarray:
        """Coefficients on Y of the image of (k_X,) or (k_X, c) coefficients on X."""
        return self.C @ np.asarray(coefficients, dtype=np.float64)

    def then(self, other: FunctionalMap) -> FunctionalMap:
        """The composition X → Y → Z: ``C_YZ C_XY``."""
        if other.k_source != self.k_target:
            raise InputError(f"cannot compose {self} with {other}")
        return FunctionalMap(other.C @ self.C)

    def inverse(self) -> FunctionalMap:
        """Y → X by the pseudo-inverse (the transpose when C is orthogonal, as for an
        isometry with orthonormal bases)."""
        return FunctionalMap(np.linalg.pinv(self.C))

    def orthogonality_error(self) -> float:
        """``‖CᵀC − I‖_F / √k``: 0 for an area-preserving map with full bases."""
        k = self.k_source
        return float(np.linalg.norm(self.C.T @ self.C - np.eye(k)) / np.sqrt(k))

    def off_diagonal_energy(self) -> float:
        """Share of ``‖C‖_F²`` off the diagonal (near 0 for an isometry between shapes whose
        eigenvalues are simple)."""
        total = float((self.C ** 2).sum())
        d = np.diagonal(self.C)
        return float(1.0 - (d ** 2).sum() / total) if total else 0.0

    def to_pointmap(self, source_basis: Basis, target_basis: Basis) -> PointMap:
        """The point map **Y → X** dual to this map X → Y (nearest neighbours in the
        spectral embedding): ``T(y) = argmin_x ‖Φ_Y[y] − (C Φ_X[x]ᵀ)ᵀ‖``.

        ``source_basis`` is Φ_X (k_X columns used), ``target_basis`` Φ_Y (k_Y columns)."""
        kx, ky = self.k_source, self.k_target
        if source_basis.k < kx or target_basis.k < ky:
            raise InputError(f"{self} needs bases of at least {kx} and {ky} eigenfunctions, "
                             f"got {source_basis.k} and {target_basis.k}")
        # Φ_Y ≈ (A_X / A_Y) Φ_X Cᵀ: B-orthonormal eigenfunctions scale as 1/√area and C as
        # √(A_Y / A_X), so shapes of different areas need this factor (1 for equal areas)
        scale = source_basis.mass.sum() / target_basis.mass.sum()
        images = scale * (source_basis.eigenvectors[:, :kx] @ self.C.T)   # (n_X, k_Y)
        return PointMap(nearest_rows(target_basis.eigenvectors[:, :ky], images),
                        source_basis.n)


def nearest_rows(queries, points) -> np.ndarray:
    """Index of the nearest row of ``points`` for each row of ``queries`` (Euclidean):
    ``argmin_p ‖q − p‖² = argmax_p ⟨q, p⟩ − ½‖p‖²``, by :func:`best_scoring_rows`.

    Raises
    ------
    ValueError
        If the arrays are not 2-D with the same number of columns.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2:
        raise InputError(f"points {p.shape} must be a 2-D array")
    return best_scoring_rows(queries, p, 0.5 * np.einsum("ij,ij->i", p, p))


#: point sets up to this size are searched by one NumPy product per block of queries,
#: larger ones by faiss (measured crossover, docs/correspondence.md)
SMALL_SEARCH = 2048


def _float32_top2(q: np.ndarray, p: np.ndarray, h: np.ndarray):
    """The best and second-best float32 scores ``⟨q, p⟩ − h[p]`` of each query and the
    index of the best (for :func:`best_scoring_rows`)."""
    if len(p) <= SMALL_SEARCH:
        pt = np.ascontiguousarray(p.T)
        block = max(1, 2 ** 22 // len(p))
        best = np.empty(len(q), np.int64)
        top = np.empty((len(q), 2), np.float32)
        for start in range(0, len(q), block):
            scores = q[start:start + block] @ pt
            scores -= h
            i = scores.argmax(axis=1)
            rows = np.arange(len(i))
            best[start:start + block], top[start:start + block, 0] = i, scores[rows, i]
            scores[rows, i] = -np.inf
            top[start:start + block, 1] = scores.max(axis=1) if len(p) > 1 else -np.inf
        return best, top
    import faiss

    index = faiss.IndexFlatIP(p.shape[1] + 1)
    index.add(np.ascontiguousarray(np.hstack([p, -h[:, None]])))
    ones = np.ones((len(q), 1), np.float32)
    top, idx = index.search(np.ascontiguousarray(np.hstack([q, ones])), 2)
    return idx[:, 0].astype(np.int64), top


def best_scoring_rows(queries, points, offsets) -> np.ndarray:
    """For each row q of ``queries``, the row p of ``points`` maximizing the score
    ``⟨q, p⟩ − offsets[p]`` — an exact nearest-neighbour search when ``offsets = ½‖p‖²``,
    and the form in which the bijective ZoomOut of :mod:`.refine` searches in k instead of
    2k dimensions.

    The float64 answer at float32 cost: the scores are computed in float32, and each query
    whose two best scores are closer than twice the float32 error bound
    ``(d + 2) ε ‖q‖ max‖p‖ + 2 ε max|offsets|`` (ε = 2⁻²³; Higham, "Accuracy and Stability of
    Numerical Algorithms", 2002, §3.1, for the dot product) is scored again in float64
    against every point (2–8 % of the queries on FAUST embeddings).  Up to
    :data:`SMALL_SEARCH` points the float32 scores come from blocked NumPy products (BLAS
    sgemm), beyond from faiss's flat inner-product index (Johnson, Douze & Jégou,
    "Billion-scale similarity search with GPUs", IEEE Trans. Big Data 2019) on
    ``[p, −offset]`` against ``[q, 1]``.  Measured on one thread (docs/correspondence.md):
    1 000 × 1 000 points in 20–100 dimensions, NumPy 6–8 ms against faiss's 9–24 ms; at
    6 890 × 6 890 the two are equal, and faiss's blocking is kept for the larger sets.

    Raises
    ------
    ValueError
        If the shapes do not fit: (m, d) queries, (n, d) points with n ≥ 1, (n,) offsets.
    """
    q64 = np.asarray(queries, dtype=np.float64)
    p64 = np.asarray(points, dtype=np.float64)
    h64 = np.asarray(offsets, dtype=np.float64)
    if (q64.ndim != 2 or p64.ndim != 2 or q64.shape[1] != p64.shape[1] or len(p64) < 1
            or h64.shape != (len(p64),)):
        raise InputError(f"queries {q64.shape}, points {p64.shape} and offsets {h64.shape} "
                         "must be (m, d), (n ≥ 1, d) and (n,)")
    best, top = _float32_top2(np.ascontiguousarray(q64, dtype=np.float32),
                              p64.astype(np.float32), h64.astype(np.float32))
    eps = float(np.finfo(np.float32).eps)
    bound = ((q64.shape[1] + 2) * eps * np.linalg.norm(q64, axis=1)
             * np.linalg.norm(p64, axis=1).max() + 2 * eps * np.abs(h64).max())
    near = np.flatnonzero(top[:, 0] - top[:, 1] <= 2 * bound)
    block = max(1, 2 ** 21 // len(p64))
    for start in range(0, len(near), block):
        rows = near[start:start + block]
        best[rows] = (q64[rows] @ p64.T - h64).argmax(axis=1)
    return best
