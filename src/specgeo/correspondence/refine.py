"""Refining a functional map: spectral ICP, ZoomOut and its bijective variant.

All alternate the two conversions of :mod:`specgeo.correspondence.maps` on a map
**X → Y** (``C`` of shape (k_Y, k_X)): the dual point map ``T: Y → X`` by nearest
neighbours, ``T(y) = argmin_x ‖Φ_X[x] Cᵀ − Φ_Y[y]‖``, then the functional map X → Y that
``T`` induces.

* **ICP** (Ovsjanikov et al. 2012, "Functional maps: a flexible representation of maps
  between shapes", ACM TOG 31(4), §6.1): keep k fixed and project C onto the orthogonal
  matrices (Procrustes, ``C ← U Vᵀ`` from ``C = U S Vᵀ``) — area-preserving isometries have
  orthogonal functional maps between unit-area bases.
* **ZoomOut** (Melzi, Ren, Rodolà, Sharma, Wonka & Ovsjanikov 2019, "ZoomOut: spectral
  upsampling for efficient shape correspondence", ACM TOG 38(6)): grow k by ``step`` every
  iteration, from the size of the initial map to ``k`` — no orthogonality constraint,
  the upsampling itself regularizes.
* **Bijective ZoomOut** (the discrete solver of Ren, Melzi, Wonka & Ovsjanikov 2021,
  "Discrete optimization for shape matching", Computer Graphics Forum 40(5), SGP): ZoomOut
  on both maps at once, X → Y (C, dual T: Y → X) and Y → X (C', dual T': X → Y), with the
  bijectivity term ``‖C' C − I‖`` written pointwise: ``T(y)`` is the x whose images
  ``(Φ_X[x] Cᵀ, Φ_X[x])`` are nearest to ``(Φ_Y[y], Φ_Y[y] C'ᵀ)``, i.e. x must both land on
  y under C and be where C' sends y, and symmetrically for ``T'``.  It repairs the
  many-to-one patches and discontinuities a one-sided ZoomOut leaves.

**Scale.** The bases are rescaled to unit area internally
(:func:`~specgeo.correspondence.scale.unit_area`); maps come back in the given bases.

**Samples.** With ``samples = (source vertices, target vertices)`` the maps are fitted on
those vertices only — point maps between the samples, and the induced C by least squares,
``C = argmin ‖Φ_Y[s] C − Φ_X[T(s)]‖`` — and the dense point map is computed at the end
(the sample-based ZoomOut of Melzi et al., §5), after one last iteration on every vertex
(ZoomOut) that makes the map of an exact isometry exact.  Farthest-point samples
(:mod:`~specgeo.correspondence.sampling`) cover the surfaces evenly.  Without samples every
vertex is used and C is the exact B-projection ``Φ_Yᵀ B_Y Φ_X[T]``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.linalg import solve_triangular

from .._deprecation import deprecated_signature
from ..errors import IndexRangeError, InputError
from ..spectrum.basis import Basis
from .maps import FunctionalMap, PointMap, best_scoring_rows, nearest_rows
from .scale import unit_area


class Refinement(NamedTuple):
    """The result of :func:`icp` and :func:`zoomout` (it unpacks as ``C, T = …``).

    Attributes
    ----------
    fmap : FunctionalMap
        The refined map X → Y.
    pointmap : PointMap
        Its dual dense point map Y → X.
    """

    fmap: FunctionalMap
    pointmap: PointMap


def _prepare(fmap: FunctionalMap, source: Basis, target: Basis, samples):
    """Unit-area bases, the map in them, its area factor, and the sample index arrays."""
    ratio = np.sqrt(float(target.mass.sum()) / float(source.mass.sum()))
    source, target = unit_area(source), unit_area(target)
    if samples is None:
        return source, target, fmap.C / ratio, ratio, None, None
    sx, sy = (np.asarray(s, dtype=np.int64) for s in samples)
    for s, b, name in ((sx, source, "source"), (sy, target, "target")):
        if s.ndim != 1 or len(s) < 1 or s.min() < 0 or s.max() >= b.n:
            raise IndexRangeError(f"{name} samples must be indices in [0, {b.n})")
    return source, target, fmap.C / ratio, ratio, sx, sy


def _least_squares(py: np.ndarray):
    """Thin QR of the sampled target basis: the least-squares fit on the first k columns
    is ``R_k⁻¹ Q_kᵀ`` for every k at once (leading columns of a QR are a QR)."""
    return np.linalg.qr(py)


def _induced(px: np.ndarray, py: np.ndarray, T: np.ndarray, k: int, target: Basis,
             qr=None) -> np.ndarray:
    """(k, k) map X → Y of the point map ``T`` (rows of ``py`` → rows of ``px``): the
    B-projection on all vertices, or with ``qr`` (of ``py``) least squares on samples."""
    if qr is None:
        return py[:, :k].T @ (target.mass @ px[T, :k])
    Q, R = qr
    return solve_triangular(R[:k, :k], Q[:, :k].T @ px[T, :k])


def _dual(C: np.ndarray, px: np.ndarray, py: np.ndarray, Cr: np.ndarray | None = None):
    """Nearest-neighbour point map Y → X of C (rows of py → rows of px); with the reverse
    map ``Cr`` (Y → X), the bijective criterion of the module docstring.

    The bijective distance ``‖Φ_Y[y] − Φ_X[x] Cᵀ‖² + ‖Φ_Y[y] C'ᵀ − Φ_X[x]‖²`` is, up to a
    term of y alone, ``‖Φ_X[x] Cᵀ‖² + ‖Φ_X[x]‖² − 2 ⟨Φ_Y[y] (C + C'ᵀ), Φ_X[x]⟩``: one
    search in k_X dimensions instead of k_X + k_Y."""
    kx, ky = C.shape[1], C.shape[0]
    images = px[:, :kx] @ C.T
    if Cr is None:
        return nearest_rows(py[:, :ky], images)
    offsets = 0.5 * (np.einsum("ij,ij->i", images, images)
                     + np.einsum("ij,ij->i", px[:, :kx], px[:, :kx]))
    return best_scoring_rows(py[:, :ky] @ (C + Cr.T), px[:, :kx], offsets)


@deprecated_signature(keyword_only=("iterations", "tol"))
def icp(fmap: FunctionalMap, source: Basis, target: Basis, *, iterations: int = 10,
        tol: float = 1e-10, samples=None) -> Refinement:
    """Spectral ICP on a map X → Y.

    Parameters
    ----------
    fmap : FunctionalMap
        The initial map X → Y.
    source, target : Basis
        Φ_X and Φ_Y.
    iterations : int
        At most this many rounds; stops early when ``‖ΔC‖_F ≤ tol``.
    samples : (source vertices, target vertices) or None
        Fit on these vertices (module docstring).

    Returns
    -------
    Refinement
        ``(fmap, pointmap)``: the refined C (square, k = the smaller of its sizes;
        √(A_Y/A_X) times an orthogonal matrix) and its dual dense point map Y → X.
    """
    source, target, C, ratio, sx, sy = _prepare(fmap, source, target, samples)
    k = min(C.shape)
    C = C[:k, :k]
    px = source.eigenvectors if sx is None else source.eigenvectors[sx]
    py = target.eigenvectors if sy is None else target.eigenvectors[sy]
    qr = None if sx is None else _least_squares(py[:, :k])
    for _ in range(iterations):
        U, _, Vt = np.linalg.svd(_induced(px, py, _dual(C, px, py), k, target, qr))
        new = U @ Vt
        done = np.linalg.norm(new - C) <= tol
        C = new
        if done:
            break
    T = _dual(C, source.eigenvectors, target.eigenvectors)
    return Refinement(FunctionalMap(ratio * C), PointMap(T, source.n))


@deprecated_signature(renamed={"k_final": "k"}, keyword_only=("step", "n_samples", "seed"))
def zoomout(fmap: FunctionalMap, source: Basis, target: Basis, k: int, *, step: int = 1,
            n_samples: int | None = None, seed: int = 0, samples=None,
            bijective: bool = False) -> Refinement:
    """ZoomOut on a map X → Y from ``k = min(fmap sizes)`` up to ``k`` eigenfunctions
    (both shapes), ``step`` at a time.

    Parameters
    ----------
    fmap : FunctionalMap
        The initial map X → Y.
    source, target : Basis
        Φ_X and Φ_Y (at least ``k`` eigenpairs each).
    k, step : int
        The final size and the increment.
    n_samples, seed : int
        Shorthand for ``samples``: that many area-weighted random vertices on each shape.
    samples : (source vertices, target vertices) or None
        Fit on these vertices, the dense map at the end (module docstring).
    bijective : bool
        Refine X → Y and Y → X jointly with the bijectivity term (Ren et al. 2021).

    Returns
    -------
    Refinement
        ``(fmap, pointmap)``: the final (k, k) map X → Y and its dual dense point map Y → X.

    Raises
    ------
    ValueError
        If ``k`` is outside [initial size, basis sizes] or ``step < 1``.
    """
    return _ZoomOut(fmap, source, target, k, step, n_samples, seed, samples,
                    bijective).finish()


@deprecated_signature(keyword_only=("step", "samples", "modes"))
def best_zoomout(fmap: FunctionalMap, source: Basis, target: Basis, k: int, score, *,
                 step: int = 1, samples=None,
                 modes: tuple[str, ...] = ("plain", "bijective")) -> tuple[Refinement, dict]:
    """The ZoomOut variants of ``modes`` on one initial map, keeping the one whose point map
    gives the lowest ``score``; only that one is carried to full resolution.

    Each variant runs its iterations (:func:`zoomout`, on the samples when given), then the
    dense dual point map of its final C, the first search of the last iteration on every
    vertex; it is scored by ``score(C_0)``, with ``C_0`` the (k_0, k_0) map that this point
    map induces (B-projection).  Only the lowest-scored variant goes on: the rest of its
    last iteration and the final dense point map — one search over every vertex for the
    one-sided ZoomOut, two for the bijective one, the searches that dominate the time of a
    sample-based ZoomOut.  The result is the winner's :func:`zoomout` result, identical to a
    run of that variant alone.  Without samples the first dense map is the final one.

    Parameters
    ----------
    fmap : FunctionalMap
        The initial map X → Y, (k_0, k_0) after truncation to its smaller size.
    source, target : Basis
        Φ_X and Φ_Y (at least ``k`` eigenpairs each).
    k : int
        The final size.
    score : callable
        ``score(C_0) → float`` for a (k_0, k_0) map X → Y between the unit-area bases
        (:func:`~specgeo.correspondence.scale.unit_area`), e.g. the fitted energy
        :meth:`~specgeo.correspondence.fmap.FunctionalMapEnergy.value`.
    step : int
        The increment of k.
    samples : (source vertices, target vertices) or None
        Fit on these vertices (module docstring).
    modes : tuple of ``"plain"`` and ``"bijective"``
        The variants: the one-sided ZoomOut (Melzi et al. 2019) and the bijective one
        (Ren et al. 2021).

    Returns
    -------
    (Refinement, dict)
        The winner's ``(fmap, pointmap)`` as :func:`zoomout` returns it, and the score of
        each mode.

    Raises
    ------
    ValueError
        On an unknown or missing mode, and as :func:`zoomout`.
    """
    if not modes or any(m not in ("plain", "bijective") for m in modes):
        raise InputError(f"modes must be a non-empty tuple of 'plain' and 'bijective', got "
                         f"{modes!r}")
    runs = [_ZoomOut(fmap, source, target, k, step, None, 0, samples, mode == "bijective")
            for mode in modes]
    scores = {mode: float(score(run.initial_size_map())) for mode, run in zip(modes, runs)}
    return runs[int(np.argmin(list(scores.values())))].finish(), scores


class _ZoomOut:
    """One ZoomOut run (module docstring): the iterations on the samples at construction,
    then :meth:`finish` (the last iteration on every vertex and the dense point map)."""

    def __init__(self, fmap, source, target, k, step, n_samples, seed, samples, bijective):
        from .sampling import area_weighted_samples

        k0 = min(fmap.k_source, fmap.k_target)
        if not k0 <= k <= min(source.k, target.k):
            raise InputError(f"k must be in [{k0}, {min(source.k, target.k)}] (the initial "
                             f"map's size and the bases' sizes), got {k}")
        if step < 1:
            raise InputError(f"step must be ≥ 1, got {step}")
        if samples is None and n_samples is not None:
            samples = (area_weighted_samples(source.mass, n_samples, seed),
                       area_weighted_samples(target.mass, n_samples, seed + 1))
        source, target, C, self.ratio, sx, sy = _prepare(fmap, source, target, samples)
        self.source, self.target, self.k, self.k0, self.bijective = (source, target, k, k0,
                                                                     bijective)
        self.exact = sx is None
        px = source.eigenvectors if self.exact else source.eigenvectors[sx]
        py = target.eigenvectors if self.exact else target.eigenvectors[sy]
        qy = None if self.exact else _least_squares(py[:, :k])
        qx = None if self.exact or not bijective else _least_squares(px[:, :k])
        C = C[:k0, :k0]
        # the reverse map Y → X from the point map X → Y that C itself suggests:
        # T'(x) = argmin_y ‖Φ_Y[y] C − Φ_X[x]‖ (the images of deltas under C's adjoint)
        Cr = _induced(py, px, nearest_rows(px[:, :k0], py[:, :k0] @ C), k0, source, qx) \
            if bijective else None
        for size in [*range(k0 + step, k, step), k] if k0 < k else []:
            T = _dual(C, px, py, Cr)
            if bijective:
                Cr, C = (_induced(py, px, _dual(Cr, py, px, C), size, source, qx),
                         _induced(px, py, T, size, target, qy))
            else:
                C = _induced(px, py, T, size, target, qy)
        self.C, self.Cr = C, Cr
        self._dense = None

    def initial_size_map(self) -> np.ndarray:
        """The (k_0, k_0) map induced (B-projection) by the dense dual point map of the
        current C — the first search of the last iteration on every vertex, or, without
        samples, the final point map — kept for :meth:`finish`."""
        fx, fy = self.source.eigenvectors, self.target.eigenvectors
        self._dense = _dual(self.C, fx, fy, self.Cr)
        return _induced(fx, fy, self._dense, self.k0, self.target)

    def finish(self) -> Refinement:
        C, Cr, k = self.C, self.Cr, self.k
        fx, fy = self.source.eigenvectors, self.target.eigenvectors
        T = self._dense if self._dense is not None else _dual(C, fx, fy, Cr)
        if self.exact:
            return Refinement(FunctionalMap(self.ratio * C), PointMap(T, self.source.n))
        # one last iteration at k on every vertex, exact B-projections
        if self.bijective:
            Cr, C = (_induced(fy, fx, _dual(Cr, fy, fx, C), k, self.source),
                     _induced(fx, fy, T, k, self.target))
        else:
            C = _induced(fx, fy, T, k, self.target)
        return Refinement(FunctionalMap(self.ratio * C), PointMap(_dual(C, fx, fy, Cr),
                                                                 self.source.n))
