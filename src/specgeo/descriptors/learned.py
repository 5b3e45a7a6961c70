"""Learned spectral descriptors (Litman & Bronstein 2014, "Learning spectral descriptors for
deformable shape correspondence", IEEE TPAMI 36(1)).

A descriptor of the generic form ``desc_q(x) = Σ_{i ≥ 2} g_q(λ_i) φ_i(x)²``
(:func:`~specgeo.descriptors.spectral_descriptor`) whose Q filters are linear combinations
of M cubic B-splines β_m in λ::

    g_q(λ) = Σ_m W_qm β_m(λ),   so   desc(x) = W p(x),   p_m(x) = Σ_i β_m(λ_i) φ_i(x)².

The splines are clamped and uniform on ``[0, λ_max]`` (they sum to 1 there) and vanish
beyond.  To make the descriptor scale-invariant each shape is normalized to unit area:
eigenvalues enter as ``A·λ`` and ``φ²`` as ``A·φ²`` (A the total mass).

``W`` is learned from corresponding pairs by the loss of Litman & Bronstein (§4, a
Mahalanobis metric learned on the spline features), with positives ``(x, T*(x))`` and
random negatives ``(x, y)``, ``y ≠ T*(x)``::

    E(W) = (1 − μ) mean_+ ‖W (p − p⁺)‖² + μ mean_− max(0, m − ‖W (p − p⁻)‖)²

minimized by SciPy's L-BFGS from the generalized-eigenvector solution of
``S₋ v = γ S₊ v`` (the directions that separate negatives most relative to positives;
S± the second moments of the feature differences).  Features are divided by their
training standard deviations first; the scaling is folded into W, so the descriptor keeps
the exact form above.  ``save``/``load`` use a plain ``.npz`` (no pickle).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.linalg as sla
from scipy.interpolate import BSpline
from scipy.optimize import minimize
from sklearn.exceptions import NotFittedError

from ..errors import InputError
from ..filters import SpectralFilter
from ..io_safety import atomic_write
from ..spectrum.basis import Basis
from .filter_bank import check_basis, first_mode

_FORMAT = "specgeo-learned-descriptor-1"


def spline_knots(lambda_max: float, n_basis: int) -> np.ndarray:
    """The clamped uniform knot vector of ``n_basis`` cubic B-splines on ``[0, lambda_max]``."""
    if not (np.isfinite(lambda_max) and lambda_max > 0):
        raise InputError(f"lambda_max must be positive and finite, got {lambda_max}")
    if int(n_basis) != n_basis or n_basis < 4:
        raise InputError(f"n_basis must be an integer ≥ 4 (cubic splines), got {n_basis}")
    inner = np.linspace(0.0, lambda_max, int(n_basis) - 2)
    return np.concatenate([[0.0] * 3, inner, [lambda_max] * 3])


def spline_values(lam, knots) -> np.ndarray:
    """``β_m(λ)`` (len(λ), M) for the knot vector of :func:`spline_knots`; 0 beyond its end."""
    lam = np.asarray(lam, dtype=np.float64)
    if lam.ndim != 1 or (lam < 0).any() or not np.isfinite(lam).all():
        raise InputError("eigenvalues must be a finite, non-negative 1-D array")
    out = np.zeros((len(lam), len(knots) - 4))
    inside = lam <= knots[-1]
    if inside.any():
        out[inside] = BSpline.design_matrix(lam[inside], knots, 3).toarray()
    return out


def _area(basis: Basis) -> float:
    return float(basis.mass.sum())


def _pairs(pairs):
    """Validate ``[(basis_X, basis_Y, T or None), …]`` (T: PointMap X → Y; None: identity)."""
    out = []
    for item in pairs:
        if len(item) not in (2, 3):
            raise InputError("each training pair is (basis_X, basis_Y) or (basis_X, basis_Y, T)")
        bx, by = check_basis(item[0]), check_basis(item[1])
        T = item[2] if len(item) == 3 else None
        if T is None:
            if bx.n != by.n:
                raise InputError(f"identity correspondence needs equal vertex counts, got "
                                 f"{bx.n} and {by.n}; pass a PointMap")
            idx = np.arange(bx.n)
        else:
            if T.n_source != bx.n or T.n_target != by.n:
                raise InputError(f"{T} does not fit bases of {bx.n} and {by.n} vertices")
            idx = T.indices
        out.append((bx, by, idx))
    if not out:
        raise InputError("fit needs at least one corresponding pair")
    return out


class LearnedDescriptor:
    """Spectral descriptor with learned B-spline filters (module docstring), sklearn-style:
    ``LearnedDescriptor(n_basis, n_out).fit(pairs).transform(basis)``.

    Parameters
    ----------
    n_basis : number M of cubic B-splines (≥ 4).
    n_out : number Q of output filters (descriptor dimension).
    margin, mu : the hinge margin m and the negative weight μ ∈ (0, 1) of the loss.
    n_samples : positives and negatives drawn per training pair (each).
    max_iter : L-BFGS iterations.
    seed : random state of the pair sampling.

    After :meth:`fit`: ``coef_`` (Q, M) the filter coefficients W (scaling folded in),
    ``knots_``, ``lambda_max_`` (in area-normalized eigenvalues), ``loss_`` and
    ``initial_loss_``.
    """

    def __init__(self, n_basis: int = 16, n_out: int = 8, *, margin: float = 1.0,
                 mu: float = 0.5, n_samples: int = 2000, max_iter: int = 300, seed: int = 0):
        spline_knots(1.0, n_basis)                               # validates n_basis
        if int(n_out) != n_out or n_out < 1:
            raise InputError(f"n_out must be a positive integer, got {n_out}")
        if n_out > n_basis:
            raise InputError(f"n_out = {n_out} exceeds n_basis = {n_basis}")
        if not margin > 0:
            raise InputError(f"margin must be positive, got {margin}")
        if not 0 < mu < 1:
            raise InputError(f"mu must be in (0, 1), got {mu}")
        if not (int(n_samples) == n_samples >= 1 and int(max_iter) == max_iter >= 1):
            raise InputError("n_samples and max_iter must be positive integers")
        self.n_basis, self.n_out = int(n_basis), int(n_out)
        self.margin, self.mu = float(margin), float(mu)
        self.n_samples, self.max_iter, self.seed = int(n_samples), int(max_iter), seed

    # ------------------------------------------------------------------ features
    def _check_fitted(self):
        if not hasattr(self, "coef_"):
            raise NotFittedError("this LearnedDescriptor is not fitted; call fit(pairs) first")

    def _spline_features(self, basis: Basis, knots) -> np.ndarray:
        start = first_mode(check_basis(basis), True)
        a = _area(basis)
        beta = spline_values(a * basis.eigenvalues[start:], knots)       # (k, M)
        phi = basis.eigenvectors[:, start:]
        return a * ((phi * phi) @ beta)

    def spline_features(self, basis: Basis) -> np.ndarray:
        """``p(x) = (Σ_i β_m(Aλ_i) A φ_i(x)²)_m``, (n, M): the features W acts on."""
        self._check_fitted()
        return self._spline_features(basis, self.knots_)

    def transform(self, basis: Basis) -> np.ndarray:
        """The learned descriptor ``W p(x)``, (n, Q)."""
        self._check_fitted()
        return self.spline_features(basis) @ self.coef_.T

    def filter(self, area: float = 1.0) -> SpectralFilter:
        """The learned bank as a :class:`~specgeo.filters.SpectralFilter` for a shape of total
        area ``area``: ``g_q(λ) = A Σ_m W_qm β_m(Aλ)``, so that
        ``spectral_descriptor(basis, model.filter(area))`` equals :meth:`transform`."""
        self._check_fitted()
        if not area > 0:
            raise InputError(f"area must be positive, got {area}")
        W, knots = self.coef_, self.knots_
        return SpectralFilter(lambda lam: area * spline_values(area * lam, knots) @ W.T,
                              "learned", {"area": area, "n_basis": self.n_basis},
                              size=self.n_out)

    # ------------------------------------------------------------------ training
    def loss(self, coef, positives, negatives) -> tuple[float, np.ndarray]:
        """``(E(W), ∇E(W))`` for difference vectors ``positives`` (N₊, M) and
        ``negatives`` (N₋, M) of the (scaled) spline features; ``coef`` is W, (Q, M)."""
        W = np.asarray(coef, dtype=np.float64).reshape(self.n_out, self.n_basis)
        zp, zn = positives @ W.T, negatives @ W.T                        # (N, Q)
        d = np.sqrt((zn * zn).sum(axis=1))
        h = np.maximum(self.margin - d, 0.0)
        e = ((1 - self.mu) * (zp * zp).sum() / len(zp) + self.mu * (h * h).sum() / len(zn))
        coeff = np.where(d > 0, h / np.where(d > 0, d, 1.0), 0.0)        # ∂h²/∂z = −2h z/d
        grad = (2 * (1 - self.mu) / len(zp)) * zp.T @ positives \
            - (2 * self.mu / len(zn)) * (zn * coeff[:, None]).T @ negatives
        return float(e), grad.ravel()

    def _differences(self, pairs, knots, rng):
        pos, neg = [], []
        for bx, by, idx in pairs:
            px, py = self._spline_features(bx, knots), self._spline_features(by, knots)
            x = rng.integers(0, bx.n, self.n_samples)
            pos.append(px[x] - py[idx[x]])
            x = rng.integers(0, bx.n, self.n_samples)
            y = rng.integers(0, by.n - 1, self.n_samples)
            y = y + (y >= idx[x])                                     # any vertex but T*(x)
            neg.append(px[x] - py[y])
        return np.vstack(pos), np.vstack(neg)

    def fit(self, pairs) -> LearnedDescriptor:
        """Learn W from ``pairs``: a sequence of ``(basis_X, basis_Y)`` (identity
        correspondence, equal vertex counts) or ``(basis_X, basis_Y, T)`` with T a
        :class:`~specgeo.correspondence.PointMap` X → Y (the ground truth)."""
        pairs = _pairs(pairs)
        # the largest area-normalized eigenvalue every training shape reaches
        lam_max = min(_area(b) * b.eigenvalues[-1] for p in pairs for b in p[:2])
        knots = spline_knots(lam_max, self.n_basis)
        rng = np.random.default_rng(self.seed)
        pos, neg = self._differences(pairs, knots, rng)
        scale = np.sqrt(np.mean(neg * neg, axis=0))
        if not (scale > 0).all():
            raise InputError("a spline feature is identically zero on the training shapes "
                             "(too few eigenpairs for n_basis splines)")
        pos, neg = pos / scale, neg / scale
        s_pos, s_neg = pos.T @ pos / len(pos), neg.T @ neg / len(neg)
        s_pos += 1e-9 * np.trace(s_pos) * np.eye(self.n_basis)
        _, vecs = sla.eigh(s_neg, s_pos, subset_by_index=(self.n_basis - self.n_out,
                                                          self.n_basis - 1))
        W0 = vecs[:, ::-1].T
        # scale so that the median negative distance is twice the margin
        W0 *= 2 * self.margin / np.median(np.linalg.norm(neg @ W0.T, axis=1))
        self.initial_loss_ = self.loss(W0, pos, neg)[0]
        res = minimize(self.loss, W0.ravel(), args=(pos, neg), jac=True, method="L-BFGS-B",
                       options={"maxiter": self.max_iter})
        self.loss_ = float(res.fun)
        self.coef_ = res.x.reshape(self.n_out, self.n_basis) / scale
        self.knots_, self.lambda_max_ = knots, float(lam_max)
        return self

    # ------------------------------------------------------------------ persistence
    def save(self, path) -> Path:
        """Write the fitted model to an ``.npz`` file (plain arrays, no pickle)."""
        self._check_fitted()
        path = Path(path)
        path = path if path.suffix == ".npz" else path.with_name(path.name + ".npz")
        with atomic_write(path) as fh:
            np.savez(fh, format=np.array(_FORMAT), coef=self.coef_, knots=self.knots_,
                     hyper=np.array([self.margin, self.mu, self.n_samples, self.max_iter]),
                     loss=np.array([self.initial_loss_, self.loss_]))
        return path

    @classmethod
    def load(cls, path) -> LearnedDescriptor:
        """Read a model written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as f:
            if "format" not in f or str(f["format"]) != _FORMAT:
                raise InputError(f"{path}: not a specgeo learned-descriptor file")
            coef, knots, hyper, loss = f["coef"], f["knots"], f["hyper"], f["loss"]
        model = cls(coef.shape[1], coef.shape[0], margin=hyper[0], mu=hyper[1],
                    n_samples=int(hyper[2]), max_iter=int(hyper[3]))
        model.coef_, model.knots_, model.lambda_max_ = coef, knots, float(knots[-1])
        model.initial_loss_, model.loss_ = float(loss[0]), float(loss[1])
        return model


__all__ = ["LearnedDescriptor", "spline_knots", "spline_values"]
