"""The two optimizers the inverse problems share: Adam and SciPy's L-BFGS-B.

Both drive a ``value_and_grad(x) -> (loss, gradient, state)`` over a flat float64 vector
and report every iterate to ``record(iteration, loss, state)``; ``state`` is whatever the
caller wants to keep (eigenvalues, positions).  Written against NumPy rather than
``torch.optim``, whose first use imports TorchDynamo (measured: 9 s on this machine).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize as scipy_minimize

from ..errors import InputError

OPTIMIZERS = ("adam", "lbfgs")


def minimize(value_and_grad, x, steps, optimizer, lr, record, bounds=None):
    """Adam (Kingma & Ba 2015, β = (0.9, 0.999)) or SciPy's L-BFGS-B for ``steps``
    iterations from ``x``; ``record(iteration, loss, state)`` sees the start
    (iteration 0) and every iterate; returns the last iterate.  ``bounds`` (lo, hi)
    applies to every entry (Adam projects each step onto the box)."""
    if optimizer not in OPTIMIZERS:
        raise InputError(f"optimizer must be one of {OPTIMIZERS}, got {optimizer!r}")
    loss, g, state = value_and_grad(x)
    record(0, loss, state)
    if optimizer == "adam":
        m, v = np.zeros_like(x), np.zeros_like(x)
        for t in range(1, steps + 1):
            m = 0.9 * m + 0.1 * g
            v = 0.999 * v + 0.001 * g * g
            x = x - lr * (m / (1 - 0.9**t)) / (np.sqrt(v / (1 - 0.999**t)) + 1e-12)
            if bounds is not None:
                x = np.clip(x, *bounds)
            loss, g, state = value_and_grad(x)
            record(t, loss, state)
        return x
    cache = {}

    def fun(z):
        cache["x"], (cache["loss"], grad, cache["state"]) = z.copy(), value_and_grad(z)
        return cache["loss"], grad

    def after(z):
        if not np.array_equal(z, cache["x"]):
            fun(z)
        after.it += 1
        record(after.it, cache["loss"], cache["state"])

    after.it = 0
    res = scipy_minimize(fun, x, jac=True, method="L-BFGS-B", callback=after,
                         bounds=None if bounds is None else [bounds] * len(x),
                         options=dict(maxiter=steps, maxcor=20, gtol=1e-12, ftol=1e-15))
    return res.x
