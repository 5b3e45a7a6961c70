"""Exact Laplace–Beltrami eigenvalues of the shapes in :mod:`specgeo.datasets.primitives`.

Each function returns the first ``k`` eigenvalues in ascending order, with multiplicity,
zero modes included (Neumann / closed surfaces start with 0).
"""

from __future__ import annotations

import numpy as np
from scipy.special import jn_zeros, jnp_zeros


def sphere_eigenvalues(k: int, radius: float = 1.0) -> np.ndarray:
    """``l(l+1)/r²`` with multiplicity ``2l+1``.

    Parameters
    ----------
    k : int
        Number of eigenvalues.
    radius : float, default 1.0
        The sphere's radius r.

    Returns
    -------
    numpy.ndarray, shape (k,)
        The eigenvalues, ascending, with multiplicity, in inverse squared length units.
    """
    vals = []
    l = 0  # noqa: E741
    while len(vals) < k:
        vals += [l * (l + 1)] * (2 * l + 1)
        l += 1  # noqa: E741
    return np.array(vals[:k], dtype=float) / radius**2


def _lattice(k: int, a: float, b: float, factor: float, start: int) -> np.ndarray:
    m = int(np.ceil(np.sqrt(k) * max(a, b) / min(a, b))) + 3
    i, j = np.meshgrid(np.arange(start, m), np.arange(start, m),
                       indexing="ij")
    return np.sort((factor * np.pi**2 * ((i / a) ** 2 + (j / b) ** 2)).ravel())[:k]


def rectangle_eigenvalues(k: int, a: float = 1.0, b: float = 1.0,
                          boundary: str = "neumann") -> np.ndarray:
    """``π²(m²/a² + n²/b²)``, m, n ≥ 0 (Neumann) or ≥ 1 (Dirichlet).

    Parameters
    ----------
    k : int
        Number of eigenvalues.
    a, b : float, default 1.0
        The side lengths.
    boundary : {"neumann", "dirichlet"}, default "neumann"
        The boundary condition (any value but "neumann" is read as Dirichlet).

    Returns
    -------
    numpy.ndarray, shape (k,)
        The eigenvalues, ascending, with multiplicity, in inverse squared length units.
    """
    return _lattice(k, a, b, 1.0, 0 if boundary == "neumann" else 1)


def flat_torus_eigenvalues(k: int, a: float = 1.0, b: float = 1.0) -> np.ndarray:
    """``4π²(m²/a² + n²/b²)`` for all integers m, n.

    Parameters
    ----------
    k : int
        Number of eigenvalues.
    a, b : float, default 1.0
        The periods of ``ℝ²/(aℤ × bℤ)``.

    Returns
    -------
    numpy.ndarray, shape (k,)
        The eigenvalues, ascending, with multiplicity, in inverse squared length units.
    """
    m = int(np.ceil(np.sqrt(k) * max(a, b) / min(a, b))) + 3
    i, j = np.meshgrid(np.arange(-m, m + 1), np.arange(-m, m + 1), indexing="ij")
    return np.sort((4 * np.pi**2 * ((i / a) ** 2 + (j / b) ** 2)).ravel())[:k]


def disk_eigenvalues(k: int, radius: float = 1.0, boundary: str = "dirichlet") -> np.ndarray:
    """Squares of Bessel zeros ``j_{m,s}`` (Dirichlet) or ``j'_{m,s}`` (Neumann) over r².

    Modes with m > 0 have multiplicity 2 (cos mθ, sin mθ); Neumann adds the zero mode.

    Parameters
    ----------
    k : int
        Number of eigenvalues.
    radius : float, default 1.0
        The disk's radius r.
    boundary : {"dirichlet", "neumann"}, default "dirichlet"
        The boundary condition (any value but "dirichlet" is read as Neumann).

    Returns
    -------
    numpy.ndarray, shape (k,)
        The eigenvalues, ascending, with multiplicity, in inverse squared length units.
    """
    zeros = jn_zeros if boundary == "dirichlet" else jnp_zeros
    vals = [] if boundary == "dirichlet" else [0.0]
    for m in range(0, k + 1):
        z = zeros(m, k) ** 2
        vals += list(z) if m == 0 else list(np.repeat(z, 2))
    return np.sort(np.array(vals))[:k] / radius**2
