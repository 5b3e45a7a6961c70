"""Geometry filtering: a :class:`~specgeo.filters.SpectralFilter` applied to the coordinates
(references §7; [Zhong] eq. 3.1.4; Vallet & Lévy 2008)::

    p̃ = Σ_i F(λ_i) p̂_i φ_i,      p̂_i = φ_iᵀ B p   (p = X, Y, Z as three functions)

Two evaluators:

* ``method="truncated"`` — through the first k eigenpairs.  The band beyond the basis is not
  lost: it is multiplied by a constant ``tail``, so ``p̃ = Φ F(Λ) p̂ + tail·(p − Φ p̂)``.
  ``tail="auto"`` is 0 for a rank filter (``lowpass(k=…)``, which keeps only its k
  coefficients) and ``F(λ_k)`` otherwise — the filter extended as a constant beyond λ_k, so
  an enhancement filter (F → 1 at high λ) keeps the details and a decaying filter drops them.
* ``method="chebyshev"`` — spectrum-free (:mod:`specgeo.kernels.chebyshev`): a polynomial in
  ``L̃ = B⁻¹L`` over the whole spectrum, no eigenpairs; for smooth filters only.

Filters for shapes: :func:`smooth_lowpass` (Butterworth), :func:`enhance` (low-frequency
enhancement), :func:`exaggerate` (band exaggeration); each is 1 at λ = 0, so the centroid
(the constant harmonic) stays in place.
"""

from __future__ import annotations

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import InputError
from ..filters import ZERO_TOL, SpectralFilter, enhance, exaggerate, smooth_lowpass  # noqa: F401
from ..kernels import apply_filter
from ..mesh.core import Mesh
from ..operators.base import Operator
from ..operators.cotangent import cotan_laplacian
from ..spectrum import Basis
from ._common import basis_of, check_k, coordinates, like

METHODS = ("truncated", "chebyshev")


def _tail(g: SpectralFilter, basis: Basis, tail) -> float:
    if tail == "auto":
        return 0.0 if g.rank is not None else float(g(basis.eigenvalues[-1:])[0])
    t = float(tail)
    if not np.isfinite(t):
        raise InputError(f"tail must be 'auto' or a finite number, got {tail!r}")
    return t


@deprecated_signature(keyword_only=("tail",))
def filter_coordinates(basis: Basis, g, x, *, tail="auto") -> np.ndarray:
    """The truncated evaluator on (n, c) fields: ``Φ F(Λ) Φᵀ B x + tail·(x − Φ Φᵀ B x)``
    (B. Vallet, B. Lévy, *Spectral geometry processing with manifold harmonics*, Computer
    Graphics Forum 2008); the first term is :func:`specgeo.kernels.apply_filter` on the
    basis.

    Parameters
    ----------
    basis : Basis
        The first k eigenpairs (Φ, Λ) and the mass matrix B.
    g : SpectralFilter or callable
        One filter ``F(λ)`` (not a bank).
    x : array_like, shape (n,) or (n, c)
        The fields to filter, e.g. the (n, 3) vertex coordinates.
    tail : "auto" or float, default "auto"
        The factor applied to the band beyond the basis, ``x − Φ Φᵀ B x``: ``"auto"`` is
        0 for a rank filter (``lowpass(k=…)``) and ``F(λ_k)`` otherwise (the filter
        extended as a constant beyond the last eigenvalue).

    Returns
    -------
    numpy.ndarray
        The filtered fields, the shape of ``x``.

    Raises
    ------
    InputError
        ``g`` is a filter bank, or ``tail`` is not ``"auto"`` nor a finite number.
    """
    g = SpectralFilter.wrap(g)
    if g.is_bank:
        raise InputError("geometry filtering takes a single filter; index the bank (g[j])")
    x = np.asarray(x, dtype=np.float64)
    out = apply_filter(basis, g, x)
    t = _tail(g, basis, tail)
    return out + t * (x - basis.synthesize(basis.project(x))) if t else out


def filter_geometry(shape, g, *, basis: Basis | None = None, k: int | None = None,
                    op: Operator | None = None, method: str = "truncated", tail="auto",
                    tol: float = 1e-8):
    """Filter the coordinates of ``shape`` (a Mesh, or (n, 3) with ``basis``/``op``) by ``g``.

    Parameters
    ----------
    g : SpectralFilter or callable ``F(λ)``
        e.g. ``lowpass(k=50)``, ``smooth_lowpass(λc)``, ``enhance(λc, 2)``,
        ``exaggerate(λ1, λ2, 3)``, ``heat(t)`` or any user function.
    basis, k : truncated evaluator: a Basis, or the number of cotangent eigenpairs to compute
        (default: the rank of a ``lowpass(k=…)``).
    op : spectrum-free evaluator: the operator (default: cotangent, FEM mass).
    method : ``"truncated"`` or ``"chebyshev"``.
    tail : truncated evaluator only, see the module docstring.
    tol : Chebyshev accuracy (relative to max |F|).

    Returns a Mesh with the same faces when ``shape`` is a Mesh, else an (n, 3) array.
    Vertices outside the free set of the basis/operator (unreferenced, in degenerate faces
    only, on a Dirichlet boundary) keep their input coordinates.

    Example
    -------
    >>> smooth = filter_geometry(mesh, lowpass(k=50))           # 50 cotangent eigenpairs
    >>> bold = filter_geometry(mesh, enhance(20.0, 2.5), basis=basis)
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    g = SpectralFilter.wrap(g)
    if method == "chebyshev":
        if op is None:
            if not isinstance(shape, Mesh):
                raise TypeError("an Operator is needed when the shape is given as an array")
            op = cotan_laplacian(shape)
        x = coordinates(shape, op.n)
        return like(shape, apply_filter(op, g, x, method="chebyshev", tol=tol), op)
    if basis is None and k is None:
        if g.rank is None:
            raise InputError("the truncated evaluator needs a basis or k (the number of "
                             "eigenpairs), or a rank filter lowpass(k=…)")
        k = g.rank
    b = basis_of(shape, check_k(k) if k is not None else basis.k, basis)
    return like(shape, filter_coordinates(b, g, coordinates(shape, b.n), tail=tail), b)


__all__ = ["smooth_lowpass", "enhance", "exaggerate", "filter_coordinates", "filter_geometry",
           "METHODS"]
