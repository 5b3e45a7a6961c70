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
    """``(h_{t_j}(anchor, x))_j`` for every vertex x, (n, q) for q times ``t``."""
    if np.ndim(anchor) != 0:
        raise InputError("anchor must be one vertex index; use heat_kernel_coordinates for many")
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    rows = kernel_rows(basis, heat(t), anchor, start=first_mode(basis, exclude_constant))
    check_free(basis, anchor, "anchor")
    return rows


@deprecated_signature(keyword_only=("exclude_constant",))
def heat_kernel_coordinates(basis: Basis, anchors, t: float, *,
                            exclude_constant: bool = True) -> np.ndarray:
    """``HKC(x) = (h_t(x, c_1), …, h_t(x, c_z))`` for every vertex x, (n, z)."""
    if np.ndim(t) != 0:
        raise InputError("t must be one time; use heat_kernel_map for many times")
    rows = kernel_rows(basis, heat(float(t)), np.atleast_1d(anchors),
                       start=first_mode(basis, exclude_constant))
    check_free(basis, anchors, "anchors")
    return rows.T


__all__ = ["heat_kernel_map", "heat_kernel_coordinates"]
