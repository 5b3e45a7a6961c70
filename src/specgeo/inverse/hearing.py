"""What one can hear: area, boundary length and Euler characteristic from eigenvalues alone.

Heat-trace asymptotics (Kac 1966; McKean & Singer 1967; [Tutorial] "direct and inverse
problems") of a compact surface with smooth boundary::

    Z(t) = Σ_i e^{−λ_i t} = A/(4πt) ∓ ℓ/(8√(πt)) + χ/6 + O(√t)       (t → 0⁺)

with ``−`` for Dirichlet and ``+`` for Neumann boundaries (no ℓ term on a closed surface,
whose remainder is O(t)).  A polygon's corners of angle θ replace χ/6 by
``Σ (π² − θ²)/(24πθ)`` (:func:`corner_constant`; 1/4 for a rectangle).

:func:`heat_trace_invariants` fits that expansion, plus one remainder term, to the trace
of the k given eigenvalues on ``t ∈ [c₁/λ_k, c₂/λ_k]``: the lower end keeps the neglected
tail ``Σ_{i>k} e^{−λ_i t} ≈ (k/c₁) e^{−c₁}`` below 1e-3, the upper end keeps t small enough
for the asymptotics.  :func:`weyl_invariants` fits the two-term Weyl law
``N(λ) ≈ Aλ/(4π) ∓ ℓ√λ/(4π)`` to the counting function instead.  Both are
least-squares fits, linear in (A, ℓ, constant).

Mesh spectra and the mass matrix.  The fit window sits at the top of the given spectrum,
where P1 eigenvalues carry their largest O(λ²h²) error: consistent ("fem") mass errs high,
lumped mass low.  On a 40-ring disk (150 Dirichlet eigenvalues) the FEM spectrum "hears"
χ = −7 and a perimeter 77 % short, the lumped one χ = 6; on an annulus (250) χ = −23 and a
negative perimeter.  Their mean, ``mass="average"``, cancels that error at second order and
hears χ = 1 and 0 with area and perimeter within 0.6 % and 3 % (docs/inverse.md).
:func:`hear` therefore computes the eigenvalues of a mesh with the averaged mass by
default; pass eigenvalues of another discretization to :func:`heat_trace_invariants` only
when they are accurate up to λ_k.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import InputError, SpectrumError
from ..mesh.core import Mesh
from ..operators import cotan_laplacian
from ..spectrum import eigenbasis

BOUNDARIES = ("dirichlet", "neumann", "closed")


@dataclass(frozen=True)
class HeardInvariants:
    """Geometric invariants estimated from a spectrum.

    Attributes
    ----------
    area, perimeter : float
        The area and the boundary length.
    constant : float
        The constant term of the heat-trace expansion.
    euler : int
        ``round(6·constant)``: the Euler characteristic for a smooth boundary (1 − number of
        holes for a planar domain, 2 − 2g for a closed surface).
    k : int
        Eigenvalues used.
    window : (float, float)
        The fitted range (of t for the heat trace, of λ for Weyl's law).
    """

    area: float
    perimeter: float
    constant: float
    euler: int
    k: int
    window: tuple[float, float]


def _check(eigenvalues, boundary: str, minimum: int) -> np.ndarray:
    if boundary not in BOUNDARIES:
        raise InputError(f"boundary must be one of {BOUNDARIES}, got {boundary!r}")
    lam = np.sort(np.asarray(eigenvalues, dtype=np.float64).ravel())
    if not np.isfinite(lam).all():
        raise InputError("eigenvalues must be finite")
    if len(lam) < minimum:
        raise SpectrumError(f"need at least {minimum} eigenvalues, got {len(lam)}")
    if lam[0] < -1e-8 * lam[-1]:
        raise SpectrumError(f"eigenvalues must be ≥ 0 (the −Δ convention), got {lam[0]}")
    if boundary == "dirichlet" and lam[0] <= 0:
        raise SpectrumError("a Dirichlet spectrum has no zero eigenvalue")
    return np.maximum(lam, 0.0)


def heat_trace(eigenvalues, t) -> np.ndarray:
    """The heat trace ``Z(t) = Σ_i exp(−λ_i t)``.

    Parameters
    ----------
    eigenvalues : array_like
    t : float or array_like
        Positive, finite times.

    Returns
    -------
    ndarray
        The shape of ``t``.

    Raises
    ------
    InputError
        If a time is not positive and finite.
    """
    lam = np.asarray(eigenvalues, dtype=np.float64).ravel()
    t = np.asarray(t, dtype=np.float64)
    if (t <= 0).any() or not np.isfinite(t).all():
        raise InputError("t must be positive and finite")
    return np.exp(-np.multiply.outer(t, lam)).sum(axis=-1)


def corner_constant(angles) -> float:
    """Heat-trace constant of a polygon with interior angles θ: ``Σ (π² − θ²)/(24πθ)`` (van den
    Berg & Srisatkunarajah, "Heat flow and Brownian motion for a region in R² with a polygonal
    boundary", Probab. Theory Relat. Fields 1988); π/2 corners give 1/16.

    Parameters
    ----------
    angles : array_like
        Interior angles in radians, in (0, 2π).

    Returns
    -------
    float

    Raises
    ------
    InputError
        On an angle outside (0, 2π).
    """
    th = np.asarray(angles, dtype=np.float64)
    if not ((th > 0) & (th < 2 * np.pi)).all():
        raise InputError("corner angles must lie in (0, 2π)")
    return float(((np.pi**2 - th**2) / (24 * np.pi * th)).sum())


def _result(coef, boundary, k, window) -> HeardInvariants:
    perimeter = 0.0 if boundary == "closed" else float(coef[1])
    constant = float(coef[1 if boundary == "closed" else 2])
    return HeardInvariants(float(coef[0]), perimeter, constant, int(np.rint(6 * constant)),
                           k, window)


@deprecated_signature(keyword_only=("window", "n_times"))
def heat_trace_invariants(eigenvalues, boundary: str = "dirichlet", *, window=(10.0, 50.0),
                          n_times: int = 40) -> HeardInvariants:
    """Area, boundary length, heat-trace constant and χ from the first k eigenvalues.

    Parameters
    ----------
    eigenvalues : (k,) the lowest eigenvalues with multiplicity (zero modes included for
        Neumann / closed problems), k ≳ 100 for χ (see the module docstring).
    boundary : ``"dirichlet"``, ``"neumann"`` or ``"closed"`` (no boundary).
    window : (c₁, c₂), the fitted times in units of 1/λ_k.

    Example
    -------
    >>> from specgeo.datasets import disk_eigenvalues
    >>> h = heat_trace_invariants(disk_eigenvalues(200))
    >>> round(h.area / np.pi, 3), round(h.perimeter / (2 * np.pi), 2), h.euler
    (1.0, 1.0, 1)
    """
    lam = _check(eigenvalues, boundary, 10)
    c1, c2 = (float(w) for w in window)
    if not 0 < c1 < c2:
        raise InputError(f"window must satisfy 0 < c1 < c2, got {window}")
    t = np.geomspace(c1, c2, int(n_times)) / lam[-1]
    z = heat_trace(lam, t)
    sign = -1.0 if boundary == "dirichlet" else 1.0
    cols = [1 / (4 * np.pi * t)]
    if boundary != "closed":
        cols.append(sign / (8 * np.sqrt(np.pi * t)))
    cols += [np.ones_like(t), t if boundary == "closed" else np.sqrt(t)]
    m = np.column_stack(cols) / z[:, None]  # relative residuals: every t weighs the same
    coef = np.linalg.lstsq(m, np.ones_like(z), rcond=None)[0]
    return _result(coef, boundary, len(lam), (t[0], t[-1]))


@deprecated_signature(keyword_only=("boundary", "mass"))
def hear(mesh: Mesh, k: int = 200, *, boundary: str | None = None,
         mass: str = "average") -> HeardInvariants:
    """Area, perimeter and χ of a triangle mesh from its first ``k`` eigenvalues.

    Parameters
    ----------
    mesh : Mesh
    k : number of eigenvalues (≳ 100 for χ)
    boundary : ``"dirichlet"`` or ``"neumann"`` on a mesh with boundary (default
        ``"dirichlet"``); a closed mesh is always ``"closed"``
    mass : mass matrix of the cotangent eigenproblem; the default ``"average"`` is the one
        whose top eigenvalues are accurate enough (module docstring: ``"fem"`` hears χ = −7
        for a disk)

    Returns
    -------
    HeardInvariants
        from :func:`heat_trace_invariants`.
    """
    closed = len(mesh.boundary_edges) == 0
    if boundary is None:
        boundary = "dirichlet"
    if boundary not in ("dirichlet", "neumann"):
        raise InputError(f"boundary must be 'dirichlet' or 'neumann', got {boundary!r}")
    op = cotan_laplacian(mesh, mass=mass, boundary="neumann" if closed else boundary)
    lam = eigenbasis(op, min(int(k), len(op.free))).eigenvalues
    return heat_trace_invariants(lam, "closed" if closed else boundary)


def weyl_invariants(eigenvalues, boundary: str = "dirichlet") -> HeardInvariants:
    """Area, boundary length and constant from the two-term Weyl law fitted to the counting
    function ``N(λ_i) = i − 1/2`` (midpoints of its steps), all k eigenvalues.

    Parameters
    ----------
    eigenvalues : array_like
        Ascending, at least 10.
    boundary : ``"dirichlet"`` or ``"neumann"``
        The boundary condition the eigenvalues belong to (it fixes the sign of the
        perimeter term).

    Returns
    -------
    HeardInvariants

    Raises
    ------
    InputError
        On another boundary or non-finite eigenvalues.
    SpectrumError
        On too few, negative or (Dirichlet) zero eigenvalues.
    """
    lam = _check(eigenvalues, boundary, 10)
    pos = lam > 0
    x = lam[pos]
    n = np.flatnonzero(pos) + 0.5
    sign = -1.0 if boundary == "dirichlet" else 1.0
    cols = [x / (4 * np.pi)]
    if boundary != "closed":
        cols.append(sign * np.sqrt(x) / (4 * np.pi))
    cols.append(np.ones_like(x))
    coef = np.linalg.lstsq(np.column_stack(cols), n, rcond=None)[0]
    return _result(coef, boundary, len(lam), (float(x[0]), float(x[-1])))


@deprecated_signature(keyword_only=("ks",))
def eigenvalues_needed(eigenvalues, estimate, ok, *, ks=None) -> int | None:
    """The smallest k such that ``ok(estimate(eigenvalues[:k']))`` holds for every tested
    truncation k' ≥ k.

    Parameters
    ----------
    eigenvalues : array_like
    estimate : callable
        ``estimate(eigenvalues[:k'])``, e.g. ``heat_trace_invariants``.
    ok : callable
        ``ok(estimate)`` → bool.
    ks : sequence of int, optional
        The tested truncations (default 10, 20, … up to all).

    Returns
    -------
    int or None
        None if no truncation passes.

    Raises
    ------
    InputError
        If a truncation is outside ``[1, len(eigenvalues)]``.
    """
    lam = np.asarray(eigenvalues, dtype=np.float64).ravel()
    ks = np.arange(10, len(lam) + 1, 10) if ks is None else np.asarray(ks, dtype=int)
    if len(ks) == 0 or ks.min() < 1 or ks.max() > len(lam):
        raise InputError(f"ks must lie in [1, {len(lam)}]")
    good = np.array([bool(ok(estimate(lam[:k]))) for k in ks])
    bad = np.flatnonzero(~good)
    if len(bad) == 0:
        return int(ks[0])
    return int(ks[bad[-1] + 1]) if bad[-1] + 1 < len(ks) else None
