"""Wavelet atoms ``ψ_{t,x}`` and how localized they are.

The atom at vertex x of the frame filter ``g_j`` ([Zhong] eq. 4.4.9–4.4.10; Hammond et al.
2011 §4) is the filter applied to a unit impulse::

    ψ_{j,x} = g_j(L̃) δ_x,   δ_x = B⁻¹ e_x = Σ_i φ_i(x) φ_i,   so  ψ_{j,x}(y) = K_{g_j}(x, y)

(the kernel row).  Localization of a function ψ around a centre, given the distance d(y)
of every vertex from it and the lumped mass ``w = B·1`` (vertex areas)::

    localization   the radius r holding a fraction ``energy`` of Σ_y w_y ψ(y)²
    spread         ( Σ_y w_y d(y)² ψ(y)² / Σ_y w_y ψ(y)² )^{1/2}, the RMS radius

Both shrink with the scale t for a regular kernel ([Zhong] §4.4.1, Hammond §5).
"""

from __future__ import annotations

import numpy as np

from ..kernels import truncated
from ..sources import check_free
from .frame import WaveletFrame
from .sgwt import Evaluator, MassSolver


def wavelet(source, frame: WaveletFrame, vertex, j: int | None = None, method: str = "auto",
            chebyshev: dict | None = None) -> np.ndarray:
    """Atoms ``ψ_{j,x} = g_j(L̃) B⁻¹ e_x`` of the frame filters (``j = 0`` the scaling
    function, ``1..J`` the wavelets ``g(t_j ·)``, ``None`` all J + 1).

    Returns (n,) for one vertex and one ``j``, (n, J+1) for ``j=None``; an array of P
    vertices adds a leading axis of length P.

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs (truncated) or the operator (Chebyshev).
    frame : WaveletFrame
        The frame.
    vertex : int or array_like of int, shape (P,)
        The centre vertex (vertices); free vertices of an Operator.
    j : int, optional
        The filter: 0 the scaling function, 1..J the wavelets; None all J + 1.
    method : {"auto", "truncated", "chebyshev"}, default "auto"
        The evaluator.
    chebyshev : dict, optional
        Options of the Chebyshev evaluator, as in :func:`~specgeo.wavelets.wavelet_transform`.

    Returns
    -------
    numpy.ndarray
        The atoms, shapes as above.

    Raises
    ------
    ValueError
        ``vertex`` not vertex indices, or a bad method.
    IndexError
        A vertex out of range or constrained.
    SourceError
        (Basis) a vertex where every function vanishes.
    """
    g = None if j is None or not isinstance(frame, WaveletFrame) else frame.filter[j]
    ev = Evaluator(source, frame, method, chebyshev, g)
    if ev.method == "truncated":
        rows = truncated.kernel_rows(source, ev.g, vertex)
        check_free(source, vertex, "vertex")
        return rows
    p = np.atleast_1d(np.asarray(vertex))
    if p.dtype.kind not in "iu" or p.ndim != 1:
        raise ValueError("vertex must be a vertex index (an int or a 1-D int array)")
    mass = MassSolver(source)
    position = np.full(source.n, -1)
    position[mass.free] = np.arange(len(mass.free))
    if np.any((p < 0) | (p >= source.n)) or np.any(position[p] < 0):
        raise IndexError(f"vertex must index a free vertex of the operator (n = {source.n}), "
                         f"got {vertex}")
    unit = np.zeros((len(mass.free), len(p)))
    unit[position[p], np.arange(len(p))] = 1.0
    out = np.moveaxis(ev.apply(mass.embed(mass.solve(unit), source.n)), 1, 0)  # (P, n[, q])
    return out[0] if np.ndim(vertex) == 0 else out


def _energy(psi, mass, distance):
    psi = np.asarray(psi, dtype=np.float64)
    d = np.asarray(distance, dtype=np.float64)
    n = d.shape[0] if d.ndim == 1 else -1
    if psi.ndim not in (1, 2) or d.ndim != 1 or psi.shape[0] != n or mass.shape != (n, n):
        raise ValueError(f"need psi (n,) or (n, q), distance (n,) and an (n, n) mass; got "
                         f"{psi.shape}, {d.shape}, {mass.shape}")
    if not (np.isfinite(psi).all() and np.isfinite(d).all()) or np.any(d < 0):
        raise ValueError("psi must be finite and distances finite and ≥ 0")
    w = np.asarray(mass.sum(axis=1)).ravel()
    e = w[:, None] * (psi.reshape(n, -1) ** 2)                         # (n, q)
    total = e.sum(axis=0)
    if np.any(total <= 0):
        raise ValueError("psi is zero: its localization is undefined")
    return psi, d, e, total


def localization(psi, mass, distance, energy: float = 0.9):
    """The smallest radius r with ``Σ_{d(y) ≤ r} w_y ψ(y)² ≥ energy · Σ_y w_y ψ(y)²``
    (``w = B·1``): a float for (n,) ``psi``, (q,) for (n, q).

    Parameters
    ----------
    psi : array_like, shape (n,) or (n, q)
        The atom(s), finite, not zero.
    mass : sparse matrix, shape (n, n)
        The mass B (its row sums weigh the vertices).
    distance : array_like, shape (n,)
        Distance of each vertex from the atom's centre, finite and ≥ 0.
    energy : float, default 0.9
        The energy fraction, in (0, 1].

    Returns
    -------
    float or numpy.ndarray, shape (q,)
        The radius, in the units of ``distance``.

    Raises
    ------
    ValueError
        ``energy`` out of range, shapes that do not agree, non-finite input, negative
        distances, or a zero ``psi``.
    """
    if not 0 < energy <= 1:
        raise ValueError(f"energy must be in (0, 1], got {energy}")
    psi, d, e, total = _energy(psi, mass, distance)
    order = np.argsort(d, kind="stable")
    cumulative = np.cumsum(e[order], axis=0) / total
    # the first sorted vertex reaching the fraction (1e-12: rounding of the cumulative sum)
    first = np.argmax(cumulative >= energy * (1 - 1e-12), axis=0)
    r = d[order][first]
    return float(r[0]) if psi.ndim == 1 else r


def spread(psi, mass, distance):
    """The RMS radius ``(Σ w d² ψ² / Σ w ψ²)^{1/2}`` (``w = B·1``): a float for (n,)
    ``psi``, (q,) for (n, q).

    Parameters
    ----------
    psi : array_like, shape (n,) or (n, q)
        The atom(s), finite, not zero.
    mass : sparse matrix, shape (n, n)
        The mass B (its row sums weigh the vertices).
    distance : array_like, shape (n,)
        Distance of each vertex from the atom's centre, finite and ≥ 0.

    Returns
    -------
    float or numpy.ndarray, shape (q,)
        The radius, in the units of ``distance``.

    Raises
    ------
    ValueError
        Shapes that do not agree, non-finite input, negative distances, or a zero ``psi``.
    """
    psi, d, e, total = _energy(psi, mass, distance)
    r = np.sqrt((d[:, None] ** 2 * e).sum(axis=0) / total)
    return float(r[0]) if psi.ndim == 1 else r
