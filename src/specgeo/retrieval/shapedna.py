"""ShapeDNA (Reuter, Wolter, Peinecke 2006; references §9): the beginning of the
Laplace–Beltrami spectrum as a shape fingerprint.

The eigenvalues of a surface scaled by α are ``λ/α²``, so multiplying by the area
(``λ·A``, surfaces) or by ``V^{2/3}`` (solids, or the volume a closed surface encloses) makes
the descriptor invariant to uniform scale; it is invariant to rigid motions and, up to
discretization, to isometric bending.  Weyl's law ``λ_i ≈ 4πi/A`` makes the entries grow
linearly; ``λ_i / i`` (reweighting) keeps the high ones from dominating the distance.

Conventions: zero eigenvalues (one per connected component) carry no shape information and
are skipped by default; ``skip_zero=False`` keeps them, which reproduces LaPy's
``normalize_ev`` + ``reweight_ev`` (weights ``1/i`` with ``i`` counted from the zero mode).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

from ..errors import InputError, SpectrumError
from ..mesh.core import Mesh, TetMesh
from ..operators import cotan_laplacian, tet_laplacian
from ..spectrum import eigenbasis

#: the metrics :func:`distance` accepts (scipy.spatial.distance names)
METRICS = ("euclidean", "cityblock", "canberra", "chebyshev", "cosine", "correlation",
           "braycurtis")
NORMALIZATIONS = ("area", "volume", None)


def enclosed_volume(shape) -> float:
    """Volume of a solid (:class:`TetMesh`) or enclosed by a closed, consistently oriented
    surface (divergence theorem, ``Σ_f det(v₀, v₁, v₂)/6``)."""
    if isinstance(shape, TetMesh):
        return shape.volume
    if len(shape.boundary_vertices):
        raise InputError("volume normalization needs a closed surface (this one has "
                         f"{len(shape.boundary_loops)} boundary loop(s)); use normalize='area'")
    v = shape.vertices[shape.faces]
    vol = float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)
    if vol == 0.0:
        raise InputError("the surface encloses no volume")
    return abs(vol)


def measure(shape, normalize: str | None = "area") -> float:
    """The factor ``A`` (area) or ``V^{2/3}`` (volume) that scale-normalizes eigenvalues;
    1 for ``normalize=None``.  For a :class:`TetMesh` ``"area"`` is its boundary area."""
    if normalize not in NORMALIZATIONS:
        raise InputError(f"normalize must be one of {NORMALIZATIONS}, got {normalize!r}")
    if normalize is None:
        return 1.0
    if normalize == "volume":
        return enclosed_volume(shape) ** (2.0 / 3.0)
    surface = shape.boundary_mesh() if isinstance(shape, TetMesh) else shape
    if not isinstance(surface, Mesh):
        raise TypeError(f"shape must be a Mesh or TetMesh, got {type(shape).__name__}")
    return surface.area


def shapedna(eigenvalues, measure: float = 1.0, *, k: int | None = None, reweight: bool = False,
             skip_zero: bool = True, n_zero: int | None = None) -> np.ndarray:
    """The ShapeDNA vector ``(λ_i · measure [/ i])`` of the first ``k`` eigenvalues.

    Parameters
    ----------
    eigenvalues : (m,) ascending eigenvalues, or a :class:`~specgeo.spectrum.Basis`.
    measure : the normalization factor (:func:`measure`: area, ``V^{2/3}`` or 1).
    k : the number of entries (default: all that are left).
    reweight : divide the i-th entry by i (1-based, after the zero modes are skipped).
    skip_zero : drop the leading ``n_zero`` zero modes (default: ``basis.info["n_zero"]``
        for a Basis, else the number of entries exactly 0, as specgeo's solver clamps them).
    """
    info = getattr(eigenvalues, "info", None)
    lam = np.asarray(getattr(eigenvalues, "eigenvalues", eigenvalues), dtype=np.float64)
    if lam.ndim != 1 or not np.isfinite(lam).all():
        raise InputError("eigenvalues must be a finite 1-D array")
    if np.any(np.diff(lam) < -1e-9 * max(1.0, np.abs(lam).max())):
        raise SpectrumError("eigenvalues must be sorted ascending")
    if not (np.isfinite(measure) and measure > 0):
        raise InputError(f"measure must be positive, got {measure}")
    if skip_zero:
        if n_zero is None:
            n_zero = int(info["n_zero"]) if info and "n_zero" in info else int(
                np.count_nonzero(lam == 0.0))
        lam = lam[n_zero:]
    k = len(lam) if k is None else int(k)
    if not 1 <= k <= len(lam):
        raise InputError(f"k must be in [1, {len(lam)}] (eigenvalues left), got {k}")
    out = lam[:k] * measure
    return out / np.arange(1, k + 1) if reweight else out


def compute(shape, k: int = 50, *, normalize: str | None = "area", reweight: bool = False,
            mass: str = "fem", skip_zero: bool = True, basis=None) -> np.ndarray:
    """ShapeDNA of a mesh: the cotangent/FEM eigenvalues (the ShapeDNA choice), normalized.

    ``basis`` reuses a precomputed :class:`~specgeo.spectrum.Basis` (it must hold at least
    ``k`` eigenvalues beyond the zero modes when ``skip_zero``).
    """
    if basis is None:
        op = (tet_laplacian(shape, mass=mass) if isinstance(shape, TetMesh)
              else cotan_laplacian(shape, mass=mass))
        basis = eigenbasis(op, k + shape_components(shape) if skip_zero else k)
    return shapedna(basis, measure(shape, normalize), k=k, reweight=reweight,
                    skip_zero=skip_zero)


def shape_components(shape) -> int:
    """Connected components (the number of zero eigenvalues of the Neumann problem)."""
    if isinstance(shape, TetMesh):
        return shape.boundary_mesh().n_components
    return shape.n_components


def distance(a, b=None, metric: str = "euclidean") -> np.ndarray | float:
    """Distance between ShapeDNA vectors: a float for two (k,) vectors, the (m, p) matrix
    for (m, k) and (p, k) arrays, the (m, m) matrix when ``b`` is None."""
    if metric not in METRICS:
        raise InputError(f"metric must be one of {METRICS}, got {metric!r}")
    A = np.atleast_2d(np.asarray(a, dtype=np.float64))
    Bm = A if b is None else np.atleast_2d(np.asarray(b, dtype=np.float64))
    if A.shape[1] != Bm.shape[1]:
        raise InputError(f"descriptor lengths differ: {A.shape[1]} and {Bm.shape[1]}")
    d = cdist(A, Bm, metric=metric)
    if b is None:
        np.fill_diagonal(d, 0.0)
        return d
    return float(d[0, 0]) if np.ndim(a) == 1 and np.ndim(b) == 1 else d


__all__ = ["shapedna", "compute", "measure", "enclosed_volume", "distance", "METRICS"]
