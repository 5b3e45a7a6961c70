"""The retrieval methods of an index — ``shapedna``, ``gps``, ``bow``, ``bofg`` (see
:mod:`specgeo.retrieval.collection`) — each with ``fit`` (vectors and state of a collection),
``transform`` (vectors of new shapes with a fitted state) and ``distances``.

:mod:`specgeo.descriptors` (also behind :mod:`.gps_histograms`) is imported where it is
used: it imports scikit-learn, about 2.5 s, which neither an index's Dask workers
(:func:`~specgeo.retrieval.records.compute_record`) nor the ShapeDNA method need."""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

from ..errors import InputError
from ..filters import heat
from ..kernels.truncated import kernel_rows
from .bag_of_words import BinaryCodes, TfIdf, Vocabulary, hamming
from .feature_graphs import N_EIG, feature_graph_spectra, hks_extrema
from .shapedna import shapedna

#: default parameters of each method (override with ``params=``)
DEFAULTS = {
    "shapedna": dict(k=50, normalize="area", reweight=True, metric="euclidean"),
    "gps": dict(d=15, n_samples=600, shells=4, bins=32, r_max=1.1, metric="l1"),
    "bow": dict(descriptor="si_hks", size=48, sigma=None, tfidf=True, presence=0.002,
                spatial=False, heat_time=0.1, bits=0, hks_times=16),
    "bofg": dict(descriptor="si_hks", size=8, rings=2, max_features=50, feature_time=0.1,
                 heat_time=0.1, hks_times=16),
}


def _common_modes(records, wanted: int) -> int:
    """``wanted``, or fewer if some shape has fewer non-zero eigenpairs (vectors of every
    shape must have the same length)."""
    return int(min([wanted] + [r.basis.k - r.meta["n_zero"] for r in records]))


class _ShapeDNA:
    @classmethod
    def fit(cls, records, p):
        state = {"k": _common_modes(records, p["k"])}
        return cls.transform(records, p, state), state

    @staticmethod
    def transform(records, p, state):
        scale = {"area": lambda m: m["area"], "volume": lambda m: m["volume"] ** (2 / 3),
                 None: lambda m: 1.0}[p["normalize"]]
        return np.array([shapedna(r.basis.eigenvalues, scale(r.meta), k=state["k"],
                                  reweight=p["reweight"], n_zero=r.meta["n_zero"])
                         for r in records])

    @staticmethod
    def distances(A, B, p):
        return cdist(A, B, p["metric"])


class _GPS:
    @classmethod
    def fit(cls, records, p):
        state = {"d": _common_modes(records, p["d"])}
        return cls.transform(records, p, state), state

    @staticmethod
    def transform(records, p, state):
        from .gps_histograms import d2_histograms
        return np.array([d2_histograms(r.basis, state["d"], p["n_samples"], p["shells"],
                                       p["bins"], p["r_max"]).ravel() for r in records])

    @staticmethod
    def distances(A, B, p):
        if p["metric"] == "chi2":
            from .gps_histograms import distance
            return np.array([[distance(a, b, "chi2") for b in B] for a in A])
        return cdist(A, B, {"l1": "cityblock", "l2": "euclidean"}[p["metric"]])


def _point_descriptors(rec, p, state):
    from ..descriptors import hks, si_hks
    if p["descriptor"] == "si_hks":
        return si_hks(rec.basis)
    if p["descriptor"] == "hks":
        return hks(rec.basis, t=state["times"])
    raise InputError(f"descriptor must be 'si_hks' or 'hks', got {p['descriptor']!r}")


def _collection_times(records, p) -> dict:
    """Plain HKS: the same absolute times for every shape (Shape Google), log-spaced between
    ``4 ln10 / median λ_k`` and ``4 ln10 / median λ₂`` of the collection."""
    if p["descriptor"] != "hks":
        return {}
    lo = np.median([r.basis.eigenvalues[-1] for r in records])
    hi = np.median([r.basis.eigenvalues[r.meta["n_zero"]] for r in records])
    return {"times": np.geomspace(4 * np.log(10) / lo, 4 * np.log(10) / hi, p["hks_times"])}


def _lambda2(rec) -> float:
    return float(rec.basis.eigenvalues[rec.meta["n_zero"]])


class _BoW:
    @classmethod
    def fit(cls, records, p):
        state = _collection_times(records, p)
        vocab = Vocabulary(p["size"], p["sigma"], log=p["descriptor"] == "hks").fit(
            [_point_descriptors(r, p, state) for r in records])
        state.update(_vocab_state(vocab))
        raw = cls._raw(records, p, state)
        if p["tfidf"] and not p["spatial"]:
            state["idf"] = TfIdf(p["presence"]).fit(raw).idf_
        vectors = cls._weighted(raw, p, state)
        if p["bits"]:
            codes = BinaryCodes(p["bits"]).fit(vectors)
            state.update(code_mean=codes.mean_, code_planes=codes.planes_)
            vectors = codes.encode(vectors)
        return vectors, state

    @staticmethod
    def _raw(records, p, state):
        vocab = _vocab_from_state(state)
        out = []
        for r in records:
            X = _point_descriptors(r, p, state)
            if p["spatial"]:
                F = vocab.spatial_bag_of_words(X, r.basis, p["heat_time"] / _lambda2(r))
                out.append(F.ravel() / r.meta["area"])
            else:
                out.append(vocab.bag_of_words(X, np.asarray(r.basis.mass.sum(axis=1)).ravel()))
        return np.array(out)

    @staticmethod
    def _weighted(raw, p, state):
        if "idf" in state:
            t = TfIdf(p["presence"])
            t.idf_ = state["idf"]
            return t.transform(raw)
        return raw / raw.sum(axis=1, keepdims=True)

    @classmethod
    def transform(cls, records, p, state):
        vectors = cls._weighted(cls._raw(records, p, state), p, state)
        if p["bits"]:
            codes = BinaryCodes(p["bits"])
            codes.mean_, codes.planes_ = state["code_mean"], state["code_planes"]
            vectors = codes.encode(vectors)
        return vectors

    @staticmethod
    def distances(A, B, p):
        if p["bits"]:
            return hamming(A, B).astype(np.float64)
        return cdist(A, B, "cityblock")


def _vocab_state(vocab) -> dict:
    return dict(words=vocab.words_, mean=vocab.mean_, scale=vocab.scale_, sigma=vocab.sigma_,
                log=vocab.log)


def _vocab_from_state(state):
    v = Vocabulary(len(state["words"]), log=bool(state["log"]))
    v.words_, v.mean_, v.scale_, v.sigma_ = (state["words"], state["mean"], state["scale"],
                                             float(state["sigma"]))
    return v


class _BoFG:
    @staticmethod
    def _features(rec, p, state):
        from ..descriptors import hks
        t = p["feature_time"] / _lambda2(rec)
        F = hks_extrema(rec.mesh.adjacency, hks(rec.basis, t=[t])[:, 0], p["rings"],
                        p["max_features"])
        return F, _point_descriptors(rec, p, state)[F]

    @classmethod
    def fit(cls, records, p):
        state = _collection_times(records, p)
        feats = [cls._features(r, p, state) for r in records]
        size = min(p["size"], sum(len(F) for F, _ in feats))
        vocab = Vocabulary(size, log=p["descriptor"] == "hks").fit([X for _, X in feats])
        state.update(_vocab_state(vocab))
        return np.array([cls._spectra(r, f, p, state) for r, f in zip(records, feats)]), state

    @staticmethod
    def _spectra(rec, feat, p, state):
        F, X = feat
        H = kernel_rows(rec.basis, heat(p["heat_time"] / _lambda2(rec)), F)[:, F]
        theta = _vocab_from_state(state).assign(X)
        return feature_graph_spectra(theta, rec.meta["area"] * 0.5 * (H + H.T)).ravel()

    @classmethod
    def transform(cls, records, p, state):
        return np.array([cls._spectra(r, cls._features(r, p, state), p, state) for r in records])

    @staticmethod
    def distances(A, B, p):
        a, b = A.reshape(len(A), -1, N_EIG), B.reshape(len(B), -1, N_EIG)
        return np.linalg.norm(a[:, None] - b[None], axis=3).sum(axis=2)


METHOD_IMPL = {"shapedna": _ShapeDNA, "gps": _GPS, "bow": _BoW, "bofg": _BoFG}
