"""Heat kernel maps and heat kernel coordinates (references §5; Ovsjanikov et al. 2010,
[Zhong] §5).

With ``h_t(x, y) = Σ_{i ≥ start} e^{−λ_i t} φ_i(x) φ_i(y)``:

* heat kernel map of an anchor ``p₀``: ``x ↦ (h_{t_1}(p₀, x), …, h_{t_q}(p₀, x))``;
* heat kernel coordinates of anchors ``c_1…c_z``: ``HKC(x) = (h_t(x, c_1), …, h_t(x, c_z))``.

As for every descriptor the constant modes are excluded by default; the heat kernel proper
(``∫ h_t(p, ·) dB = 1`` on a closed shape) is ``exclude_constant=False``, and differs by the
constant ``1/A`` per component.
"""

from __future__ import annotations

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import InputError
from ..filters import heat
from ..kernels.truncated import kernel_rows
from ..sources import check_free
from ..spectrum.basis import Basis
from .filter_bank import first_mode


@deprecated_signature(renamed={"times": "t"}, keyword_only=("exclude_constant",))
def heat_kernel_map(basis: Basis, anchor: int, t, *, exclude_constant: bool = True) -> np.ndarray:
    """Heat kernel map ``(h_{t_j}(anchor, x))_j`` of one anchor (Ovsjanikov et al.,
    "One point isometric matching with the heat kernel", SGP 2010).

    Parameters
    ----------
    basis : Basis
        The eigenpairs.
    anchor : int
        The anchor vertex.
    t : float or (q,) array_like
        Heat times.
    exclude_constant : bool
        Skip the zero modes.

    Returns
    -------
    (n, q) ndarray

    Raises
    ------
    InputError
        If ``anchor`` is not one vertex index.
    SourceError
        If the anchor is a vertex where every eigenfunction vanishes.
    """
    if np.ndim(anchor) != 0:
        raise InputError("anchor must be one vertex index; use heat_kernel_coordinates for many")
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    rows = kernel_rows(basis, heat(t), anchor, start=first_mode(basis, exclude_constant))
    check_free(basis, anchor, "anchor")
    return rows


@deprecated_signature(keyword_only=("exclude_constant",))
def heat_kernel_coordinates(basis: Basis, anchors, t: float, *,
                            exclude_constant: bool = True) -> np.ndarray:
    """Heat kernel coordinates ``HKC(x) = (h_t(x, c_1), …, h_t(x, c_z))`` of z anchors
    (Ovsjanikov et al., SGP 2010).

    Parameters
    ----------
    basis : Basis
        The eigenpairs.
    anchors : (z,) array_like of int
        Anchor vertices.
    t : float
        One heat time.
    exclude_constant : bool
        Skip the zero modes.

    Returns
    -------
    (n, z) ndarray

    Raises
    ------
    InputError
        If ``t`` is not a scalar.
    SourceError
        If an anchor is a vertex where every eigenfunction vanishes.
    """
    if np.ndim(t) != 0:
        raise InputError("t must be one time; use heat_kernel_map for many times")
    rows = kernel_rows(basis, heat(float(t)), np.atleast_1d(anchors),
                       start=first_mode(basis, exclude_constant))
    check_free(basis, anchors, "anchors")
    return rows.T


__all__ = ["heat_kernel_map", "heat_kernel_coordinates"]
