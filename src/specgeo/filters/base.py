"""The :class:`SpectralFilter` type and the scale helpers of the filter families."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: eigenvalues at or below this value are treated as zero by the singular filters: only
#: exact zeros (the eigensolvers clamp the zero modes to 0.0).  An absolute threshold such as
#: 1e-10 would be a unit: λ₂ of a unit sphere scaled by 1e5 is 2e-10.
ZERO_TOL = float(np.finfo(np.float64).tiny)


class SpectralFilter:
    """A filter ``g(λ)`` (or a bank of ``q`` filters) with a name and its parameters.

    Parameters
    ----------
    function : callable
        ``function(lam)`` for a float array ``lam`` of shape ``(k,)`` returns ``(k,)``
        values, or ``(k, q)`` values for a bank.  It must accept any λ ≥ 0.
    name : str
        Shown in reprs, reports and file names.
    params : dict
        The parameters the filter was built from (documentation and cache keys).
    size : int or None
        ``q`` for a bank, ``None`` for a single filter.
    rank : int or None
        Set only by rank-defined filters (``lowpass(k=…)``): the filter keeps the first
        ``rank`` eigenpairs whatever their eigenvalues, so it needs a spectrum and
        spectrum-free evaluators reject it.
    complex_valued : bool
        ``g`` takes complex values (e.g. :func:`schrodinger`): it is evaluated as complex128
        and the truncated and Chebyshev evaluators return complex results; the other
        evaluators refuse it.
    """

    def __init__(self, function: Callable, name: str = "user", params: dict | None = None,
                 size: int | None = None, rank: int | None = None,
                 complex_valued: bool = False):
        if not callable(function):
            raise TypeError(f"a spectral filter needs a callable, got {type(function).__name__}")
        self.function = function
        self.name = name
        self.params = dict(params or {})
        self.size = size
        self.rank = rank
        self.complex_valued = bool(complex_valued)

    @classmethod
    def wrap(cls, g) -> SpectralFilter:
        """``g`` itself if it is a filter, else a user filter around the callable ``g``."""
        return g if isinstance(g, SpectralFilter) else cls(g, getattr(g, "__name__", "user"))

    @property
    def is_bank(self) -> bool:
        return self.size is not None

    def __call__(self, eigenvalues) -> np.ndarray:
        """``g(λ)``: ``(k,)`` for a single filter, ``(k, q)`` for a bank of ``q``.

        A rank filter (``lowpass(k=…)``) reads the eigenvalues as a sorted spectrum."""
        lam = np.asarray(eigenvalues, dtype=np.float64)
        if lam.ndim != 1:
            raise ValueError(f"eigenvalues must be a 1-D array, got shape {lam.shape}")
        if np.isnan(lam).any():
            raise ValueError("eigenvalues contain NaN")
        raw = np.asarray(self.function(lam))
        if np.iscomplexobj(raw) and not self.complex_valued:
            raise ValueError(f"filter {self.name!r} returned complex values; build it with "
                             "complex_valued=True")
        out = raw.astype(np.complex128 if self.complex_valued else np.float64)
        expected = (len(lam),) if self.size is None else (len(lam), self.size)
        if out.shape != expected:
            out = np.broadcast_to(out, expected).copy() if out.ndim == 0 else out
            if out.shape != expected:
                raise ValueError(f"filter {self.name!r} returned shape {out.shape} for "
                                 f"{len(lam)} eigenvalues; expected {expected}")
        if not np.isfinite(out).all():
            bad = lam[~np.isfinite(out).reshape(len(lam), -1).all(axis=1)]
            raise ValueError(f"filter {self.name!r} is not finite at λ = {bad[:5]}")
        return out

    def bank(self, scales) -> SpectralFilter:
        """The bank ``(g(s_j λ))_j`` of this single filter at the given scales (wavelets)."""
        if self.is_bank:
            raise ValueError(f"{self.name!r} is already a bank")
        s = np.atleast_1d(np.asarray(scales, dtype=np.float64))
        g = self.function
        return SpectralFilter(lambda lam: np.stack([g(sj * lam) for sj in s], axis=-1),
                              f"{self.name}-bank", {**self.params, "scales": s}, size=len(s),
                              complex_valued=self.complex_valued)

    def __getitem__(self, j) -> SpectralFilter:
        """The ``j``-th filter of a bank, as a single filter."""
        size = self.size
        if size is None:
            raise TypeError(f"{self.name!r} is a single filter, not a bank")
        if not -size <= j < size:
            raise IndexError(f"bank of {size} filters has no filter {j}")
        return SpectralFilter(lambda lam: self(lam)[:, j], f"{self.name}[{j}]", self.params,
                              complex_valued=self.complex_valued)

    def __repr__(self) -> str:
        shown = {k: (f"array({len(v)})" if isinstance(v, np.ndarray) and v.size > 4 else v)
                 for k, v in self.params.items()}
        bank = f", bank of {self.size}" if self.is_bank else ""
        return f"SpectralFilter({self.name}{bank}, {shown})"


def _scales(x) -> tuple[np.ndarray, int | None]:
    """An array of scales and the bank size (``None`` for a scalar)."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim > 1:
        raise ValueError(f"scales must be a number or a 1-D array, got shape {a.shape}")
    if a.ndim == 1 and len(a) == 0:
        raise ValueError("empty list of scales")
    return a, (None if a.ndim == 0 else len(a))


def _outer(lam, s):
    """``λ s`` as (k,) for a scalar scale, (k, q) for a bank."""
    return lam * s if s.ndim == 0 else lam[:, None] * s[None, :]


def _positive(name, a):
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(f"{name} must be finite and positive, got {a}")
