"""Shape Google: bags of geometric words (Ovsjanikov, Bronstein, Bronstein, Guibas 2009;
Bronstein et al., ACM TOG 2011; [Zhong] §5.3.1; references §9).

* A **vocabulary** ``W₁…W_V``: k-means (scikit-learn's ``MiniBatchKMeans``) of point
  descriptors (HKS, SI-HKS…) pooled from a collection, after standardizing each column.
* **Soft assignment** ``θ_i(x) = c(x) exp(−‖K(x) − W_i‖² / 2σ²)`` with ``c(x)`` making
  ``Σ_i θ_i(x) = 1``; default σ a quarter of the mean distance between words (Zhong).
* **Bag of words** ``f(M) = ∫ Θ(x) dμ(x) ≈ Θᵀ a``, ``a = B·1`` the vertex areas; divided by
  the area it is the word frequency vector (entries sum to 1).
* **Spatially sensitive bag of words** ``F(M) = ∫∫ Θ(x) Θ(y)ᵀ h_t(x, y) dμ(x) dμ(y)``.
  With the truncated heat kernel ``h_t = Φ e^{−tΛ} Φᵀ`` this is ``Pᵀ e^{−tΛ} P``,
  ``P = Φᵀ B Θ`` — O(nkV) instead of the O(n²) double integral.
* **TF-IDF**: a word ``i`` is present in a shape when its frequency exceeds ``presence``;
  ``idf_i = ln((1 + m)/(1 + df_i)) + 1`` over the m training shapes (scikit-learn's
  smoothed idf) and the weighted vectors are L1-normalized.
* **Binary codes** (compact indexing with Hamming distance): signs of ``bits`` random
  projections of the centred vectors (Charikar 2002), for which the expected normalized
  Hamming distance is the angle between the vectors over π.

Every fitted object saves to ``.npz`` (arrays) with its parameters as JSON inside — never
pickle.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.spatial.distance import cdist, pdist
from threadpoolctl import threadpool_limits

from .._deprecation import deprecated_signature
from ..errors import InputError
from ..io_safety import atomic_write
from ..spectrum.basis import Basis

_VOCAB, _TFIDF, _CODES = "specgeo-vocabulary-1", "specgeo-tfidf-1", "specgeo-binary-codes-1"


def _points(X, what="descriptors") -> np.ndarray:
    a = np.asarray(X, dtype=np.float64)
    if a.ndim != 2 or len(a) == 0 or not np.isfinite(a).all():
        raise InputError(f"{what} must be a finite, non-empty (n, d) array, got shape {a.shape}")
    return a


def _save(path, fmt: str, params: dict, **arrays) -> Path:
    path = Path(path)
    path = path if path.suffix == ".npz" else path.with_name(path.name + ".npz")
    with atomic_write(path) as fh:
        np.savez(fh, format=np.array(fmt), params=np.array(json.dumps(params)), **arrays)
    return path


def _load(path, fmt: str):
    with np.load(path, allow_pickle=False) as z:
        if "format" not in z.files or str(z["format"]) != fmt:
            raise InputError(f"{path}: not a {fmt} file")
        return json.loads(str(z["params"])), {k: z[k] for k in z.files
                                               if k not in ("format", "params")}


class Vocabulary:
    """A vocabulary of ``size`` geometric words with soft assignment (module docstring).

    Parameters
    ----------
    size : number of words V.
    sigma : assignment width in standardized units (default: a quarter of the mean
        distance between words, set by :meth:`fit`).
    max_points : at most this many descriptors are pooled for k-means, the same number
        from each shape, drawn with ``seed``.
    log : take ``log`` of the descriptors first (for HKS, whose values span decades).
    seed : the seed of the sampling and of k-means.
    """

    @deprecated_signature(renamed={"random_state": "seed"})
    def __init__(self, size: int = 48, sigma: float | None = None, max_points: int = 50000,
                 log: bool = False, seed: int = 0):
        if int(size) != size or size < 1:
            raise InputError(f"size must be a positive integer, got {size}")
        if sigma is not None and not (np.isfinite(sigma) and sigma > 0):
            raise InputError(f"sigma must be positive, got {sigma}")
        if int(max_points) != max_points or max_points < size:
            raise InputError(f"max_points must be an integer ≥ size, got {max_points}")
        self.size, self.sigma, self.max_points = int(size), sigma, int(max_points)
        self.log, self.seed = bool(log), int(seed)

    def _features(self, X) -> np.ndarray:
        X = _points(X)
        if self.log:
            if not (X > 0).all():
                raise InputError("log=True needs positive descriptors")
            X = np.log(X)
        return X

    def fit(self, descriptors) -> Vocabulary:
        """Fit on one (n, d) array or a list of per-shape (n_i, d) arrays."""
        from sklearn.cluster import MiniBatchKMeans

        shapes = [descriptors] if isinstance(descriptors, np.ndarray) else list(descriptors)
        if not shapes:
            raise InputError("no descriptors to fit a vocabulary on")
        rng = np.random.default_rng(self.seed)
        per = max(1, self.max_points // len(shapes))
        pool = []
        for X in shapes:
            X = self._features(X)
            pool.append(X if len(X) <= per else X[np.sort(rng.choice(len(X), per, replace=False))])
        if len({X.shape[1] for X in pool}) != 1:
            raise InputError("the shapes' descriptors have different numbers of columns")
        pool = np.vstack(pool)
        if len(pool) < self.size:
            raise InputError(f"{len(pool)} descriptors cannot make {self.size} words")
        self.mean_ = pool.mean(axis=0)
        sd = pool.std(axis=0)
        self.scale_ = np.where(sd > 0, sd, 1.0)
        # one thread: MiniBatchKMeans' small OpenMP steps are 10–60× slower when their
        # threads compete for busy cores (measured: 3 s against 0.05 s for 600 points)
        with threadpool_limits(1):
            km = MiniBatchKMeans(n_clusters=self.size, random_state=self.seed,
                                 n_init=3, batch_size=2048).fit((pool - self.mean_) / self.scale_)
        self.words_ = km.cluster_centers_
        if self.sigma is None:
            self.sigma_ = 0.25 * float(pdist(self.words_).mean()) if self.size > 1 else 1.0
        else:
            self.sigma_ = float(self.sigma)
        return self

    def _check_fitted(self):
        if not hasattr(self, "words_"):
            raise InputError("the vocabulary is not fitted; call fit() or load()")

    def assign(self, X) -> np.ndarray:
        """Soft assignment Θ, (n, V), rows summing to 1."""
        self._check_fitted()
        X = self._features(X)
        if X.shape[1] != self.words_.shape[1]:
            raise InputError(f"descriptors have {X.shape[1]} columns, the vocabulary "
                             f"{self.words_.shape[1]}")
        Z = (X - self.mean_) / self.scale_
        d2 = cdist(Z, self.words_, "sqeuclidean")
        w = np.exp(-(d2 - d2.min(axis=1, keepdims=True)) / (2 * self.sigma_**2))
        return w / w.sum(axis=1, keepdims=True)

    def bag_of_words(self, X, areas) -> np.ndarray:
        """``f = Θᵀ a`` (V,): area-weighted word frequencies (``Σ f`` = total area)."""
        a = np.asarray(areas, dtype=np.float64)
        if a.shape != (len(X),) or (a < 0).any():
            raise InputError("areas must be (n,) non-negative vertex areas")
        return self.assign(X).T @ a

    def spatial_bag_of_words(self, X, basis: Basis, t: float) -> np.ndarray:
        """``F = Pᵀ e^{−tΛ} P``, ``P = Φᵀ B Θ`` (V, V): word pairs weighted by the heat
        kernel."""
        if not isinstance(basis, Basis) or basis.n != len(X):
            raise InputError("basis must be the Basis of the shape the descriptors are on")
        if not (np.isfinite(t) and t > 0):
            raise InputError(f"t must be positive, got {t}")
        P = basis.project(self.assign(X))
        return P.T @ (np.exp(-t * basis.eigenvalues)[:, None] * P)

    def save(self, path) -> Path:
        self._check_fitted()
        return _save(path, _VOCAB, dict(size=self.size, sigma=self.sigma, sigma_=self.sigma_,
                                        max_points=self.max_points, log=self.log,
                                        random_state=self.seed),   # the file's key
                     words=self.words_, mean=self.mean_, scale=self.scale_)

    @classmethod
    def load(cls, path) -> Vocabulary:
        p, a = _load(path, _VOCAB)
        v = cls(p["size"], p["sigma"], p["max_points"], p["log"], p["random_state"])
        v.words_, v.mean_, v.scale_, v.sigma_ = a["words"], a["mean"], a["scale"], p["sigma_"]
        return v


class TfIdf:
    """TF-IDF weighting of bags of words (module docstring)."""

    def __init__(self, presence: float = 0.0):
        if not presence >= 0:
            raise InputError(f"presence must be ≥ 0, got {presence}")
        self.presence = float(presence)

    @staticmethod
    def _tf(F) -> np.ndarray:
        F = _points(F, "bags of words")
        if (F < 0).any() or not (F.sum(axis=1) > 0).all():
            raise InputError("bags of words must be non-negative with a positive sum")
        return F / F.sum(axis=1, keepdims=True)

    def fit(self, F) -> TfIdf:
        tf = self._tf(F)
        df = (tf > self.presence).sum(axis=0)
        self.idf_ = np.log((1 + len(tf)) / (1 + df)) + 1.0
        return self

    def transform(self, F) -> np.ndarray:
        if not hasattr(self, "idf_"):
            raise InputError("TfIdf is not fitted; call fit() or load()")
        w = self._tf(F) * self.idf_
        return w / w.sum(axis=1, keepdims=True)

    def save(self, path) -> Path:
        return _save(path, _TFIDF, dict(presence=self.presence), idf=self.idf_)

    @classmethod
    def load(cls, path) -> TfIdf:
        p, a = _load(path, _TFIDF)
        t = cls(p["presence"])
        t.idf_ = a["idf"]
        return t


class BinaryCodes:
    """``bits``-bit codes ``sign(R (x − mean))`` with Gaussian random R (packed uint8),
    drawn with ``seed`` (Charikar, "Similarity estimation techniques from rounding
    algorithms", STOC 2002)."""

    @deprecated_signature(renamed={"random_state": "seed"})
    def __init__(self, bits: int = 64, seed: int = 0):
        if int(bits) != bits or bits < 1:
            raise InputError(f"bits must be a positive integer, got {bits}")
        self.bits, self.seed = int(bits), int(seed)

    def fit(self, X) -> BinaryCodes:
        X = _points(X, "vectors")
        self.mean_ = X.mean(axis=0)
        self.planes_ = np.random.default_rng(self.seed).normal(size=(self.bits, X.shape[1]))
        return self

    def encode(self, X) -> np.ndarray:
        """(m, ⌈bits/8⌉) uint8 codes."""
        if not hasattr(self, "planes_"):
            raise InputError("BinaryCodes is not fitted; call fit() or load()")
        X = _points(X, "vectors")
        return np.packbits((X - self.mean_) @ self.planes_.T > 0, axis=1)

    def save(self, path) -> Path:
        return _save(path, _CODES, dict(bits=self.bits, random_state=self.seed),  # file key
                     mean=self.mean_, planes=self.planes_)

    @classmethod
    def load(cls, path) -> BinaryCodes:
        p, a = _load(path, _CODES)
        c = cls(p["bits"], p["random_state"])
        c.mean_, c.planes_ = a["mean"], a["planes"]
        return c


def hamming(A, B) -> np.ndarray:
    """Hamming distances (number of differing bits) between packed codes, (m, p)."""
    A = np.atleast_2d(np.asarray(A, dtype=np.uint8))
    B = np.atleast_2d(np.asarray(B, dtype=np.uint8))
    if A.shape[1] != B.shape[1]:
        raise InputError(f"code lengths differ: {A.shape[1]} and {B.shape[1]} bytes")
    return np.bitwise_count(A[:, None, :] ^ B[None, :, :]).sum(axis=2).astype(np.int64)


__all__ = ["Vocabulary", "TfIdf", "BinaryCodes", "hamming"]
