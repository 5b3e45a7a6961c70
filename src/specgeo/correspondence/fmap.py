"""Functional maps from descriptors (Ovsjanikov et al. 2012; Nogneng & Ovsjanikov 2017).

For a map X → Y with bases Φ_X (k_X) and Φ_Y (k_Y), descriptors D_X (n_X, q) and D_Y
(n_Y, q) and their coefficients ``A = Φ_X⁺ D_X``, ``D = Φ_Y⁺ D_Y`` (``Φ⁺ = Φᵀ B``), the
(k_Y, k_X) matrix ``C`` minimizes::

    E(C) = w_d ‖C A − D‖² + w_l ‖C Λ_X − Λ_Y C‖² + w_c Σ_j ‖C M_j^X − M_j^Y C‖²

— descriptor preservation, commutativity with the Laplacian, and commutativity with the
multiplication operators ``M_j = Φ⁺ diag(d_j) Φ`` of the descriptors.  Without the third
term the energy splits into one small linear system per row of C (solved exactly);
with it, the energy is still a convex quadratic in C: its normal equations are solved
directly up to :data:`DENSE_LIMIT` unknowns (k ≤ 64: a 4096² matrix, 134 MB) and by
matrix-free conjugate gradients beyond (each product O(c·k³)) — exact to ``tol``, where
L-BFGS stalls short of the minimizer on these problems.

Both bases are first rescaled to unit area (:mod:`specgeo.correspondence.scale`: the
multiplication operators scale as A^{-1/2} otherwise, so that a weight tuned at area 1 was
10⁴ times weaker in TOSCA units), then the descriptor columns are scaled to unit B-norm on
each shape, so that the weights mean the same on every mesh and at every scale; the
Laplacian term uses eigenvalues divided by the largest one of the two shapes.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import LinearOperator, cg

from .._deprecation import deprecated_signature
from ..errors import ConvergenceError, InputError

from ..spectrum.basis import Basis
from .maps import FunctionalMap

#: up to this many unknowns (k_target·k_source) the normal equations are solved densely
DENSE_LIMIT = 4096


def _coefficients(basis: Basis, k: int, descriptors) -> np.ndarray:
    d = np.asarray(descriptors, dtype=np.float64)
    if d.ndim == 1:
        d = d[:, None]
    if d.shape[0] != basis.n:
        raise InputError(f"descriptors have {d.shape[0]} rows for a basis of {basis.n} vertices")
    if not np.isfinite(d).all():
        raise InputError("descriptors contain NaN or inf")
    norms = np.sqrt(np.einsum("nq,nq->q", d, basis.mass @ d))
    d = d / np.where(norms > 0, norms, 1.0)
    phi = basis.eigenvectors[:, :k]
    return phi.T @ (basis.mass @ d), d


def _multiplication(basis: Basis, phi, d) -> np.ndarray:
    """(c, k, k) operators ``M_j = ½(Φᵀ B diag(d_j) Φ + its transpose)``: multiplication by
    ``d_j`` in the basis, symmetrized (with a consistent mass, ``B diag(d)`` is not
    symmetric; its symmetric part approximates the weighted mass ``∫ d φ_i φ_k``)."""
    M = np.stack([phi.T @ (basis.mass @ (phi * d[:, [j]])) for j in range(d.shape[1])])
    return 0.5 * (M + M.transpose(0, 2, 1))


def _hessian_of_commutators(pairs, k_source: int, k_target: int) -> np.ndarray:
    """Hessian of ``Σ w ‖C M − N C‖²`` over (M (c, kx, kx), N (c, ky, ky), w) in row-major
    vec C: ``vec(C M) = (I ⊗ Mᵀ) vec C`` and ``vec(N C) = (N ⊗ I) vec C`` give
    ``w Σ_c (I ⊗ M Mᵀ + NᵀN ⊗ I − N ⊗ M − Nᵀ ⊗ Mᵀ)``."""
    Ix, Iy = np.eye(k_source), np.eye(k_target)
    H = np.zeros((k_source * k_target,) * 2)
    for M, N, w in pairs:
        H += w * (np.kron(Iy, np.einsum("cij,ckj->ik", M, M))
                  + np.kron(np.einsum("cji,cjk->ik", N, N), Ix)
                  - sum(np.kron(n, m) + np.kron(n.T, m.T) for n, m in zip(N, M)))
    return H


class FunctionalMapEnergy:
    """The energy of :func:`fit_functional_map` on unit-area bases, built once: ``solve()``
    gives its minimizer, ``value(C)`` its value at any (k_target, k) map between the unit-area
    bases (e.g. to compare refined maps by the objective they should minimize).

    Parameters
    ----------
    source, target : Basis
    source_descriptors, target_descriptors : (n, q) arrays
    k, k_target : int
    descriptor_weight, laplacian_weight, commutativity_weight, orientation_weight : float
    n_commutativity : int or None
    source_mesh, target_mesh : Mesh
    orientation : ``"preserving"`` or ``"reversing"``
    tol : float
        All as for :func:`fit_functional_map`.

    Attributes
    ----------
    area_ratio : float
        √(A_target / A_source): C between the given bases = area_ratio · C between unit ones.
    k_source, k_target : int
        The sizes of C.

    Raises
    ------
    InputError
        As :func:`fit_functional_map`.
    """

    @deprecated_signature(renamed={"k_source": "k"}, keyword_only=("k_target",))
    def __init__(self, source: Basis, target: Basis, source_descriptors, target_descriptors,
                 k: int = 30, *, k_target: int | None = None,
                 descriptor_weight: float = 1.0, laplacian_weight: float = 1e-2,
                 commutativity_weight: float = 1e-1, n_commutativity: int | None = 32,
                 orientation_weight: float = 0.0, source_mesh=None, target_mesh=None,
                 orientation: str = "preserving", tol: float = 1e-9):
        from .scale import unit_area

        k_target = k if k_target is None else k_target
        if not (1 <= k <= source.k and 1 <= k_target <= target.k):
            raise InputError(f"k={k}, k_target={k_target} exceed the bases "
                             f"({source.k}, {target.k} eigenpairs)")
        if min(descriptor_weight, laplacian_weight, commutativity_weight,
               orientation_weight) < 0:
            raise InputError("weights must be non-negative")
        if orientation not in ("preserving", "reversing"):
            raise InputError("orientation must be 'preserving' or 'reversing', got "
                             f"{orientation!r}")
        if orientation_weight > 0 and (source_mesh is None or target_mesh is None):
            raise InputError("the orientation term needs source_mesh and target_mesh")
        #: √(A_target / A_source): C between the given bases = area_ratio · C between unit ones
        self.area_ratio = np.sqrt(float(target.mass.sum()) / float(source.mass.sum()))
        source, target = unit_area(source), unit_area(target)
        self.A, dx = _coefficients(source, k, source_descriptors)
        self.D, dy = _coefficients(target, k_target, target_descriptors)
        if self.A.shape[1] != self.D.shape[1]:
            raise InputError(f"{self.A.shape[1]} source and {self.D.shape[1]} target "
                             "descriptors differ")
        scale = max(source.eigenvalues[k - 1], target.eigenvalues[k_target - 1], 1e-300)
        lx, ly = source.eigenvalues[:k] / scale, target.eigenvalues[:k_target] / scale
        self.R2 = (ly[:, None] - lx[None, :]) ** 2             # Laplacian term, entrywise
        self.wd, self.wl, self.tol = descriptor_weight, laplacian_weight, tol
        self.k_source, self.k_target = k, k_target
        cols = np.arange(dx.shape[1]) if n_commutativity is None else np.unique(
            np.linspace(0, dx.shape[1] - 1, min(n_commutativity, dx.shape[1])).astype(int))
        px, py = source.eigenvectors[:, :k], target.eigenvectors[:, :k_target]
        self.pairs = []                 # (M (c, kx, kx), N (c, ky, ky), w): w Σ ‖C M − N C‖²
        if commutativity_weight > 0:
            self.pairs.append((_multiplication(source, px, dx[:, cols]),
                               _multiplication(target, py, dy[:, cols]), commutativity_weight))
        if orientation_weight > 0:
            from .orientation import orientation_operators

            sign = 1.0 if orientation == "preserving" else -1.0
            self.pairs.append((orientation_operators(source_mesh, px, dx[:, cols]),
                               sign * orientation_operators(target_mesh, py, dy[:, cols]),
                               orientation_weight))

    def value(self, C) -> float:
        """``E(C)`` for a (k_target, k_source) map between the unit-area bases."""
        C = np.asarray(C, dtype=np.float64)[:self.k_target, :self.k_source]
        e = self.wd * np.sum((C @ self.A - self.D) ** 2) + self.wl * np.sum(self.R2 * C ** 2)
        for M, N, w in self.pairs:
            e += w * np.sum((np.einsum("ij,cjk->cik", C, M) - np.einsum("cij,jk->cik", N, C)) ** 2)
        return float(e)

    def _rows(self) -> np.ndarray:
        # without operator terms, row i:  (w_d A Aᵀ + w_l diag(R2[i])) cᵢ = w_d A dᵢ
        A, D = self.A, self.D
        G, rhs = self.wd * (A @ A.T), self.wd * (A @ D.T)      # (kx, kx), (kx, ky)
        return np.stack([np.linalg.solve(G + self.wl * np.diag(self.R2[i]), rhs[:, i])
                         for i in range(self.k_target)])

    def solve(self) -> np.ndarray:
        """The minimizer C (k_target, k_source) between the unit-area bases."""
        A, D, kx, ky, wd = self.A, self.D, self.k_source, self.k_target, self.wd
        if not self.pairs:
            return self._rows()
        if kx * ky <= DENSE_LIMIT:
            H = (wd * np.kron(np.eye(ky), A @ A.T) + self.wl * np.diag(self.R2.ravel())
                 + _hessian_of_commutators(self.pairs, kx, ky))
            return np.linalg.lstsq(H, wd * (D @ A.T).ravel(), rcond=None)[0].reshape(ky, kx)

        def gradient(x):          # ½ ∇E
            C = x.reshape(ky, kx)
            g = wd * (C @ A - D) @ A.T + self.wl * self.R2 * C
            for M, N, w in self.pairs:
                r = np.einsum("ij,cjk->cik", C, M) - np.einsum("cij,jk->cik", N, C)
                g += w * (np.einsum("cik,cjk->ij", r, M) - np.einsum("cji,cjk->ik", N, r))
            return g.ravel()

        # E is quadratic: solve ∇E(C) = 0, i.e. H vec C = −∇E(0) with H C = ∇E(C) − ∇E(0),
        # by conjugate gradients warm-started at the per-row solution without operator terms
        g_zero = gradient(np.zeros(kx * ky))
        H = LinearOperator((g_zero.size,) * 2, matvec=lambda x: gradient(x) - g_zero)
        x, info = cg(H, -g_zero, x0=self._rows().ravel(), rtol=self.tol, atol=0.0,
                     maxiter=20 * g_zero.size)
        if info > 0:
            raise ConvergenceError(f"functional map: CG did not reach rtol={self.tol} in "
                                   f"{info} steps")
        return x.reshape(ky, kx)


@deprecated_signature(renamed={"k_source": "k"}, keyword_only=("k_target",))
def fit_functional_map(source: Basis, target: Basis, source_descriptors, target_descriptors,
                       k: int = 30, *, k_target: int | None = None,
                       descriptor_weight: float = 1.0, laplacian_weight: float = 1e-2,
                       commutativity_weight: float = 1e-1, n_commutativity: int | None = 32,
                       orientation_weight: float = 0.0, source_mesh=None, target_mesh=None,
                       orientation: str = "preserving", tol: float = 1e-9) -> FunctionalMap:
    """The functional map **source → target** (a (k_target, k) matrix) minimizing the
    energy of the module docstring, plus, with ``orientation_weight > 0``, the orientation
    term ``w_o Σ_j ‖C O^X_j ∓ O^Y_j C‖²`` of Ren et al. 2018 (see
    :mod:`~specgeo.correspondence.orientation`; ``−`` for ``orientation="preserving"``,
    ``+`` for ``"reversing"``, e.g. to find a shape's self-symmetry).

    Parameters
    ----------
    source, target : Basis
        Eigenbases; they are rescaled to unit area internally
        (:func:`~specgeo.correspondence.scale.unit_area`), so the weights mean the same at
        every scale and the fit does not depend on the units.  The returned C is expressed
        in the given bases (it carries the factor √(A_target / A_source)).
    source_descriptors, target_descriptors : (n, q) arrays
        Corresponding descriptor columns.
    k, k_target : int
        Sizes of the map: eigenfunctions of the source and of the target (``k_target``
        defaults to ``k``); C is (k_target, k).
    descriptor_weight, laplacian_weight, commutativity_weight, orientation_weight : float
        The weights w_d, w_l, w_c, w_o (non-negative).
    n_commutativity : int or None
        Descriptor columns (evenly spaced; ``None`` = all) that enter the commutativity and
        orientation terms.
    source_mesh, target_mesh : Mesh
        The triangle meshes of the bases, needed for the orientation term; their faces must
        be oriented consistently (both outward).
    orientation : ``"preserving"`` or ``"reversing"``.
    tol : float
        Relative tolerance of the conjugate-gradient solve (more than DENSE_LIMIT unknowns).

    Returns
    -------
    FunctionalMap
        ``C`` source → target.  To get a point map source → target, fit the map target →
        source and call its :meth:`~FunctionalMap.to_pointmap` (see
        :mod:`specgeo.correspondence.maps`).

    Raises
    ------
    ValueError
        On sizes that exceed the bases, negative weights, non-finite or mismatched
        descriptors, or an orientation term without meshes.
    ConvergenceError
        If conjugate gradients do not reach ``tol``.
    """
    energy = FunctionalMapEnergy(
        source, target, source_descriptors, target_descriptors, k, k_target=k_target,
        descriptor_weight=descriptor_weight, laplacian_weight=laplacian_weight,
        commutativity_weight=commutativity_weight, n_commutativity=n_commutativity,
        orientation_weight=orientation_weight, source_mesh=source_mesh,
        target_mesh=target_mesh, orientation=orientation, tol=tol)
    return FunctionalMap(energy.area_ratio * energy.solve())
