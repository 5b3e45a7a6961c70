"""The :class:`Basis`: the first k eigenpairs ``(λ, Φ)`` with their mass matrix ``B``.

``Φᵀ B Φ = I``; eigenvalues ascending; eigenvectors of constrained (Dirichlet or
unreferenced) vertices are zero there.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..io_safety import atomic_write
from ..operators.base import Operator

_FORMAT = "specgeo-basis-1"


class Basis:
    """Eigenvalues (k,), eigenvectors (n, k) and the mass matrix (n×n sparse) of the
    generalized problem ``L φ_i = λ_i B φ_i``, the eigenvectors B-orthonormal
    (``Φᵀ B Φ = I``).

    Parameters
    ----------
    eigenvalues : array_like, shape (k,)
        λ_i, ascending.
    eigenvectors : array_like, shape (n, k)
        φ_i as columns.
    mass : sparse matrix or array_like, shape (n, n)
        The mass matrix B (stored as CSR).
    info : dict, optional
        How the basis was computed (method, seconds, residuals, zero-mode count…), kept as
        ``self.info``.

    Raises
    ------
    ValueError
        The shapes do not agree (eigenvectors not (n, k) for an n×n mass and k eigenvalues).
    """

    def __init__(self, eigenvalues, eigenvectors, mass, info: dict | None = None):
        self.eigenvalues = np.asarray(eigenvalues, dtype=np.float64)
        self.eigenvectors = np.asarray(eigenvectors, dtype=np.float64)
        self.mass = sp.csr_matrix(mass)
        if self.eigenvectors.shape != (self.mass.shape[0], len(self.eigenvalues)):
            raise ValueError("eigenvectors must be (n, k) with n the mass size, k the "
                             f"number of eigenvalues; got {self.eigenvectors.shape}, "
                             f"{self.mass.shape}, {self.eigenvalues.shape}")
        self.info = dict(info or {})

    @property
    def k(self) -> int:
        return len(self.eigenvalues)

    @property
    def n(self) -> int:
        return self.eigenvectors.shape[0]

    def __repr__(self) -> str:
        return f"Basis(n={self.n}, k={self.k})"

    def __len__(self) -> int:
        return self.k

    def project(self, f) -> np.ndarray:
        """Coefficients ``f̂ = Φᵀ B f`` of (n,) or (n, c) functions."""
        return self.eigenvectors.T @ (self.mass @ np.asarray(f, dtype=np.float64))

    def synthesize(self, coefficients) -> np.ndarray:
        """Functions ``Φ c`` from (k,) or (k, c) coefficients."""
        return self.eigenvectors @ np.asarray(coefficients, dtype=np.float64)

    def truncate(self, k: int) -> Basis:
        """The first ``k`` eigenpairs."""
        if not 1 <= k <= self.k:
            raise ValueError(f"k must be in [1, {self.k}], got {k}")
        return Basis(self.eigenvalues[:k], self.eigenvectors[:, :k], self.mass,
                     {**self.info, "truncated_from": self.k})

    def orthonormality_error(self) -> float:
        """``max |Φᵀ B Φ − I|``."""
        g = self.eigenvectors.T @ (self.mass @ self.eigenvectors)
        return float(np.abs(g - np.eye(self.k)).max())

    def residuals(self, stiffness) -> np.ndarray:
        """Backward errors ``‖Lφ − λBφ‖ / ((‖L‖ + |λ|‖B‖)‖φ‖)`` per eigenpair (∞-norms of
        the matrices); ~1e-16 means exact to machine precision, zero modes included.

        ``stiffness`` is L, or the :class:`~specgeo.operators.Operator` the basis solves:
        then only the rows of its free vertices count (the eigenproblem holds there; a
        Dirichlet or unreferenced vertex is fixed to zero, and its row of ``Lφ`` is the
        reaction at the constraint, not a residual)."""
        rows = None
        if isinstance(stiffness, Operator):
            rows = None if len(stiffness.free) == stiffness.n else stiffness.free
            stiffness = stiffness.stiffness
        L, B = (stiffness, self.mass) if rows is None else (stiffness[rows], self.mass[rows])
        norm = lambda m: float(abs(m).sum(axis=1).max())  # noqa: E731
        nl, nb = norm(L), norm(B)
        out = np.empty(self.k)
        for c in range(0, self.k, 64):  # in column chunks: no (n, k) temporaries
            phi, lam = self.eigenvectors[:, c:c + 64], self.eigenvalues[c:c + 64]
            r = L @ phi - (B @ phi) * lam
            den = (nl + np.abs(lam) * nb) * np.linalg.norm(phi, axis=0)
            out[c:c + 64] = np.linalg.norm(r, axis=0) / np.where(den > 0, den, 1.0)
        return out

    # ------------------------------------------------------------------ I/O
    def to_arrays(self) -> dict:
        """The basis as plain arrays (no pickle needed): ``eigenvalues``, ``eigenvectors``
        and the CSR parts ``mass_data``, ``mass_indices``, ``mass_indptr`` of the (n, n) mass
        matrix; :meth:`from_arrays` inverts it.  :meth:`save` writes these arrays, and a
        retrieval index stores them in its shape files."""
        m = self.mass.tocsr()
        return dict(eigenvalues=self.eigenvalues, eigenvectors=self.eigenvectors,
                    mass_data=m.data, mass_indices=m.indices, mass_indptr=m.indptr)

    @classmethod
    def from_arrays(cls, arrays, info: dict | None = None) -> Basis:
        """The basis of :meth:`to_arrays` output (a mapping with at least those five keys;
        ``mass_shape`` is optional: the mass matrix is square of the eigenvectors' rows)."""
        n = len(arrays["eigenvectors"])
        shape = tuple(arrays["mass_shape"]) if "mass_shape" in arrays else (n, n)
        mass = sp.csr_matrix((arrays["mass_data"], arrays["mass_indices"],
                              arrays["mass_indptr"]), shape=shape)
        return cls(arrays["eigenvalues"], arrays["eigenvectors"], mass, info)

    def save(self, path) -> Path:
        """Write an ``.npz`` (no pickle) atomically (:func:`specgeo.io_safety.atomic_write`)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(path.suffix + ".npz") if path.suffix else path.with_suffix(".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path) as fh:
            np.savez(fh, format=np.array(_FORMAT), mass_shape=np.array(self.mass.shape),
                     info=np.array(json.dumps(self.info, default=_jsonable)),
                     **self.to_arrays())
        return path

    @classmethod
    def load(cls, path) -> Basis:
        """Read a file written by :meth:`save` (raises ``ValueError`` if it is not one)."""
        with np.load(path, allow_pickle=False) as z:
            if "format" not in z.files or str(z["format"]) != _FORMAT:
                raise ValueError(f"{path}: not a specgeo basis file")
            return cls.from_arrays(z, json.loads(str(z["info"])))

def _jsonable(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serializable: {type(x)}")
