"""An index of a collection of meshes for shape retrieval.

``build_index(folder_or_list, out, method)`` computes each shape's eigenbasis once — on this
machine or on a Dask cluster (:mod:`specgeo.retrieval.parallel`) — and stores it, one file
per shape, in the index folder::

    out/index.json            entries (source, sha256, status, error), parameters
    out/shapes/<name>.npz     mesh (after repair), eigenbasis, area, volume, provenance
    out/descriptors/<m>.npz   the vectors of method m, its vocabulary and state (cached)

Writes are atomic (:mod:`specgeo.io_safety`), and a shape file records the SHA-256 of its
mesh file, the basis parameters and a SHA-256 of its arrays (:func:`arrays_sha256`): an
interrupted run leaves only complete files, and running again recomputes exactly the shapes
whose file is missing, stale (mesh or parameters changed), unreadable (truncated, not a
zip) or tampered with (checksum mismatch) — the last two with a
:class:`~specgeo.errors.SpecgeoWarning`.  A descriptor file that fails its checksum is
recomputed from the shapes, with a warning.  ``index.json`` is validated when an index is
opened (missing keys, a shape file outside ``shapes/`` → :class:`IndexFormatError`).  A mesh
that cannot be read or solved is reported in ``index.json`` and skipped; it never aborts
the others.  A shape of c connected components gets ``k + c − 1`` eigenpairs (c zero
modes), so every shape — indexed or queried — has at least ``k − 1`` non-zero modes.

Methods (descriptors computed from the stored bases, cached per method; references §9):

``shapedna``  area-normalized, reweighted first eigenvalues, Euclidean distance;
``gps``       GPS D2 histograms, L1 distance;
``bow``       Shape Google bag of words of SI-HKS (or HKS) with TF-IDF, L1 distance
              (``spatial=True``: SS-BoW; ``bits > 0``: binary codes, Hamming distance);
``bofg``      bag of feature graphs on HKS maxima, ``Σ_i ‖S_i − S_i'‖``.

Times of heat kernels are relative to each shape (``t = c / λ₂``) and heat kernels are
multiplied by the area, so ``bow`` (spatial) and ``bofg`` are scale invariant with SI-HKS;
plain HKS uses the same absolute times for every shape (from the collection's median
``λ₂`` and ``λ_k``) as in Shape Google, and is therefore not.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import tempfile
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.spatial.distance import cdist

from ..errors import IndexFormatError, InputError, SpecgeoError, SpecgeoWarning
from ..io_safety import atomic_write
from ..mesh.core import Mesh
from ..spectrum.basis import Basis
from . import parallel

FORMAT, RECORD_FORMAT, DESCRIPTOR_FORMAT = ("specgeo-index-1", "specgeo-shape-record-1",
                                            "specgeo-descriptors-1")
MESH_SUFFIXES = (".off", ".obj", ".ply", ".stl", ".vtk")
METHODS = ("shapedna", "gps", "bow", "bofg")
#: default parameters of each method (override with ``params=``)
DEFAULTS = {
    "shapedna": dict(k=50, normalize="area", reweight=True, metric="euclidean"),
    "gps": dict(d=15, n_samples=600, shells=4, bins=32, r_max=1.1, metric="l1"),
    "bow": dict(descriptor="si_hks", size=48, sigma=None, tfidf=True, presence=0.002,
                spatial=False, heat_time=0.1, bits=0, hks_times=16),
    "bofg": dict(descriptor="si_hks", size=8, rings=2, max_features=50, feature_time=0.1,
                 heat_time=0.1, hks_times=16),
}
BASIS_DEFAULTS = dict(k=100, mass="fem")


# ------------------------------------------------------------------ files
def _write_json(path: Path, obj) -> None:
    with atomic_write(path, "w") as fh:
        json.dump(obj, fh, indent=1, allow_nan=False)


def _write_npz(path: Path, **arrays) -> None:
    with atomic_write(path) as fh:
        np.savez(fh, **arrays)


def arrays_sha256(arrays: dict) -> str:
    """SHA-256 of named arrays: name, dtype, shape and bytes of each, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    return h.hexdigest()


#: what np.load / zipfile raise on a damaged .npz
_UNREADABLE = (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, json.JSONDecodeError)


def _read_checked(path: Path, what: str) -> dict:
    """All arrays of an ``.npz`` written with a ``checksum`` member, verified.

    Raises :class:`IndexFormatError` naming the file when it cannot be read or its arrays
    do not match their checksum."""
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except _UNREADABLE as exc:
        raise IndexFormatError(f"{path}: unreadable {what} ({type(exc).__name__}: {exc})") \
            from None
    stored = str(arrays.pop("checksum", ""))
    if stored != arrays_sha256(arrays):
        raise IndexFormatError(f"{path}: {what} fails its checksum (tampered or corrupt)")
    return arrays


def _write_checked(path: Path, **arrays) -> None:
    _write_npz(path, checksum=np.array(arrays_sha256(arrays)), **arrays)


def list_meshes(folder_or_list) -> list[tuple[str, Path]]:
    """``(name, path)`` of the meshes of a folder (recursive, by suffix, sorted) or of a list
    file (one path per line, relative to the list file; ``#`` starts a comment)."""
    src = Path(folder_or_list)
    if src.is_dir():
        return [(p.relative_to(src).as_posix(), p) for p in sorted(src.rglob("*"))
                if p.is_file() and p.suffix.lower() in MESH_SUFFIXES]
    if not src.is_file():
        raise FileNotFoundError(f"{src}: no such folder or list file")
    out = []
    for line in src.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            p = Path(line)
            out.append((line, p if p.is_absolute() else src.parent / p))
    if len({n for n, _ in out}) != len(out):
        raise ValueError(f"{src}: a mesh is listed twice")
    return out


def _slug(name: str) -> str:
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", name)[-80:]
    return f"{safe}-{hashlib.sha1(name.encode()).hexdigest()[:8]}"


# ------------------------------------------------------------------ per-shape work
def compute_record(data: bytes, suffix: str, k: int, mass: str) -> dict:
    """The stored part of one shape, from the bytes of its mesh file: the repaired mesh,
    its first ``k + c − 1`` cotangent/``mass`` eigenpairs (c connected components, so at
    least ``k − 1`` non-zero modes), area and enclosed volume (NaN if open).
    Bad input returns ``{"error": message}`` (no retry helps it)."""
    from ..mesh import read_mesh, repair
    from ..operators import cotan_laplacian
    from ..spectrum import eigenbasis
    from .shapedna import enclosed_volume

    tmp = tempfile.mkdtemp()
    path = Path(tmp) / f"mesh{suffix}"
    try:
        path.write_bytes(data)
        mesh = read_mesh(path)
        if not isinstance(mesh, Mesh):
            raise ValueError(f"a retrieval index takes triangle meshes, got {type(mesh).__name__}")
        fixed = repair(mesh)
        mesh = fixed.mesh
        if mesh.n_vertices < 4:
            raise ValueError(f"{mesh.n_vertices} vertices left after repair")
        k_zero = int(k) + mesh.n_components - 1   # one zero mode per component
        basis = eigenbasis(cotan_laplacian(mesh, mass=mass), min(k_zero, mesh.n_vertices - 1))
    except (SpecgeoError, ValueError, OSError) as exc:
        return {"error": f"{type(exc).__name__}: {exc}".replace(str(path), "<mesh>")}
    finally:
        path.unlink(missing_ok=True)
        os.rmdir(tmp)
    try:
        volume = enclosed_volume(mesh)
    except ValueError:
        volume = float("nan")
    m = basis.mass
    return dict(vertices=mesh.vertices, faces=mesh.faces, eigenvalues=basis.eigenvalues,
                eigenvectors=basis.eigenvectors, mass_data=m.data, mass_indices=m.indices,
                mass_indptr=m.indptr, n_zero=int(basis.info["n_zero"]), area=mesh.area,
                volume=volume, repair_log=fixed.log, seconds=float(basis.info["seconds"]))


@dataclass
class Record:
    """One stored shape: its (repaired) ``mesh``, ``basis`` and ``meta`` (provenance,
    area, volume, repair log)."""

    name: str
    mesh: Mesh
    basis: Basis
    meta: dict

    @classmethod
    def from_result(cls, name: str, res: dict, meta: dict) -> Record:
        n = len(res["vertices"])
        mass = sp.csr_matrix((res["mass_data"], res["mass_indices"], res["mass_indptr"]),
                             shape=(n, n))
        basis = Basis(res["eigenvalues"], res["eigenvectors"], mass,
                      {"n_zero": int(res["n_zero"])})
        return cls(name, Mesh(res["vertices"], res["faces"]), basis, meta)


def _meta(name, sha, basis_params, res) -> dict:
    return dict(format=RECORD_FORMAT, source=name, sha256=sha, basis=basis_params,
                area=float(res["area"]), volume=float(res["volume"]),
                n_zero=int(res["n_zero"]), repair_log=list(res["repair_log"]),
                seconds=res["seconds"])


_RECORD_ARRAYS = ("vertices", "faces", "eigenvalues", "eigenvectors", "mass_data",
                  "mass_indices", "mass_indptr")


def _save_record(path: Path, res: dict, meta: dict) -> None:
    _write_checked(path, meta=np.array(json.dumps(meta)),  # volume NaN: Python JSON
                   **{k: res[k] for k in _RECORD_ARRAYS})


def _load_record(path: Path) -> tuple[dict, dict]:
    """``(arrays, meta)`` of a shape file, checksum verified (:class:`IndexFormatError`)."""
    arrays = _read_checked(path, "shape file")
    try:
        meta = json.loads(str(arrays.pop("meta")))
        missing = [k for k in _RECORD_ARRAYS if k not in arrays]
    except _UNREADABLE as exc:
        raise IndexFormatError(f"{path}: unreadable shape file ({exc})") from None
    if meta.get("format") != RECORD_FORMAT or missing:
        raise IndexFormatError(f"{path}: not a shape file of this version")
    return arrays, meta


def _reusable(path: Path, sha: str, basis_params: dict) -> bool:
    """Whether the shape file at ``path`` is complete, intact and up to date (a damaged
    one is reported with a warning, to be recomputed)."""
    if not path.is_file():
        return False
    try:
        _, meta = _load_record(path)
    except IndexFormatError as exc:
        warnings.warn(f"{exc}; recomputing it", SpecgeoWarning, stacklevel=3)
        return False
    return meta["sha256"] == sha and meta["basis"] == basis_params


# ------------------------------------------------------------------ the index
class Index:
    """An index folder written by :func:`build_index` (see the module docstring).

    ``names`` are the indexed shapes (relative paths), in order; ``failed`` maps the
    shapes that could not be indexed to their error; ``stats`` (after a build) lists the
    shapes ``computed``, ``reused`` and ``failed`` by that build."""

    def __init__(self, path):
        self.path = Path(path)
        f = self.path / "index.json"
        if not f.is_file():
            raise FileNotFoundError(f"{self.path}: not an index (no index.json)")
        info = _validated(f)
        self.info = info
        self.method = info["method"]
        self.basis_params = info["basis"]
        self.method_params = info["params"]
        self.entries = info["entries"]
        self.names = [e["name"] for e in self.entries if e["status"] == "ok"]
        self.failed = {e["name"]: e["error"] for e in self.entries if e["status"] != "ok"}
        self.stats: dict = {}

    def __repr__(self) -> str:
        return f"Index({str(self.path)!r}, {len(self.names)} shapes, method={self.method!r})"

    def _entry(self, name) -> dict:
        for e in self.entries:
            if e["name"] == name and e["status"] == "ok":
                return e
        raise KeyError(f"{name!r} is not an indexed shape of {self.path}")

    def record(self, name: str) -> Record:
        e = self._entry(name)
        try:
            res, meta = _load_record(self.path / "shapes" / e["file"])
        except IndexFormatError as exc:
            raise IndexFormatError(f"{exc}; run 'specgeo index' again to recompute it") \
                from None
        res.update(n_zero=meta["n_zero"])
        return Record.from_result(name, res, meta)

    def params(self, method: str | None = None, overrides: dict | None = None) -> dict:
        method = method or self.method
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        p = {**DEFAULTS[method], **(self.method_params.get(method, {}))}
        bad = set(overrides or {}) - set(p)
        if bad:
            raise ValueError(f"unknown {method} parameter(s) {sorted(bad)}; "
                             f"known: {sorted(p)}")
        return {**p, **(overrides or {})}

    def labels(self, csv_path=None) -> list[str]:
        from .labels import labels_for
        return labels_for(self.names, csv_path)

    # ---------------------------------------------------------- descriptors
    def descriptors(self, method: str | None = None, params: dict | None = None):
        """``(vectors (m, dim), state)`` of the indexed shapes for ``method``; computed from
        the stored bases once, then read from ``descriptors/<method>.npz``."""
        method = method or self.method
        p = self.params(method, params)
        key = hashlib.sha256(json.dumps([method, p, self.basis_params,
                                         [(e["name"], e["sha256"]) for e in self.entries
                                          if e["status"] == "ok"]],
                                        sort_keys=True).encode()).hexdigest()
        cache = self.path / "descriptors" / f"{method}-{key[:16]}.npz"
        if cache.is_file():
            try:
                z = _read_checked(cache, "descriptor file")
                if str(z.get("format")) != DESCRIPTOR_FORMAT:
                    raise IndexFormatError(f"{cache}: not a descriptor file of this version")
                return z["vectors"], _state_from_npz(z)
            except (IndexFormatError, *_UNREADABLE) as exc:
                warnings.warn(f"{exc}; recomputing it", SpecgeoWarning, stacklevel=2)
        records = [self.record(n) for n in self.names]
        vectors, state = METHOD_IMPL[method].fit(records, p)
        cache.parent.mkdir(exist_ok=True)
        _write_checked(cache, format=np.array(DESCRIPTOR_FORMAT), vectors=vectors,
                       **_state_to_npz(state))
        return vectors, state

    def distance_matrix(self, method: str | None = None, params: dict | None = None) -> np.ndarray:
        """(m, m) distances between the indexed shapes."""
        method = method or self.method
        p = self.params(method, params)
        V, _ = self.descriptors(method, params)
        D = METHOD_IMPL[method].distances(V, V, p)
        np.fill_diagonal(D, 0.0)
        return D

    def query(self, target, top: int = 10, method: str | None = None,
              params: dict | None = None) -> list[dict]:
        """The ``top`` nearest indexed shapes to ``target``: an indexed shape's name (it is
        left out of its own answer) or a mesh file.  Each answer: rank, name, distance."""
        method = method or self.method
        p = self.params(method, params)
        if int(top) != top or top < 1:
            raise ValueError(f"top must be a positive integer, got {top}")
        V, state = self.descriptors(method, params)
        if str(target) in self.names:
            i = self.names.index(str(target))
            d = METHOD_IMPL[method].distances(V[i:i + 1], V, p)[0]
            d[i] = np.inf
        else:
            path = Path(target)
            res = parallel.single_threaded(compute_record, path.read_bytes(), path.suffix,
                                           self.basis_params["k"], self.basis_params["mass"])
            if "error" in res:
                raise InputError(f"{path}: {res['error']}")
            rec = Record.from_result(path.name, res, _meta(path.name, "", self.basis_params, res))
            v = METHOD_IMPL[method].transform([rec], p, state)
            d = METHOD_IMPL[method].distances(v, V, p)[0]
        order = np.argsort(d, kind="stable")[: int(top)]
        order = order[np.isfinite(d[order])]
        return [dict(rank=r + 1, name=self.names[j], distance=float(d[j]))
                for r, j in enumerate(order)]


def _state_to_npz(state: dict) -> dict:
    arrays = {f"state_{k}": v for k, v in state.items() if isinstance(v, np.ndarray)}
    other = {k: v for k, v in state.items() if not isinstance(v, np.ndarray)}
    return dict(state_json=np.array(json.dumps(other)), **arrays)


def _state_from_npz(z: dict) -> dict:
    state = json.loads(str(z["state_json"]))
    state.update({k[6:]: v for k, v in z.items() if k.startswith("state_") and k != "state_json"})
    return state


_INDEX_KEYS = ("format", "method", "basis", "params", "entries")
_ENTRY_KEYS = ("name", "file", "sha256", "status", "error")
_SHAPE_FILE = re.compile(r"[A-Za-z0-9._-]+\.npz")


def _validated(f: Path) -> dict:
    """The content of an ``index.json``, checked: every key present, every shape file a
    plain name inside ``shapes/`` (no path can leave the index)."""
    try:
        info = json.loads(f.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise IndexFormatError(f"{f}: not valid JSON ({exc})") from None
    if not isinstance(info, dict) or info.get("format") != FORMAT:
        raise IndexFormatError(f"{f}: not a specgeo index file (format {FORMAT!r} expected)")
    missing = [k for k in _INDEX_KEYS if k not in info]
    if missing:
        raise IndexFormatError(f"{f}: missing key(s) {', '.join(missing)}")
    basis = info["basis"]
    if (not isinstance(basis, dict) or not isinstance(basis.get("k"), int)
            or not isinstance(basis.get("mass"), str)):
        raise IndexFormatError(f"{f}: 'basis' must hold an integer k and a mass name")
    if info["method"] not in METHODS or not isinstance(info["params"], dict):
        raise IndexFormatError(f"{f}: unknown method {info['method']!r} or bad 'params'")
    if not isinstance(info["entries"], list):
        raise IndexFormatError(f"{f}: 'entries' must be a list")
    for i, e in enumerate(info["entries"]):
        if not isinstance(e, dict) or [k for k in _ENTRY_KEYS if k not in e]:
            raise IndexFormatError(f"{f}: entry {i} lacks one of {', '.join(_ENTRY_KEYS)}")
        if not (isinstance(e["file"], str) and _SHAPE_FILE.fullmatch(e["file"])
                and e["file"] not in (".npz", "..npz")):
            raise IndexFormatError(f"{f}: entry {i} names the shape file {e['file']!r}, "
                                   "which is not a plain file name inside shapes/")
    return info


# ------------------------------------------------------------------ methods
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
        from .shapedna import shapedna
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
    raise ValueError(f"descriptor must be 'si_hks' or 'hks', got {p['descriptor']!r}")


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
        from .bag_of_words import BinaryCodes, TfIdf, Vocabulary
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
        from .bag_of_words import TfIdf
        if "idf" in state:
            t = TfIdf(p["presence"])
            t.idf_ = state["idf"]
            return t.transform(raw)
        return raw / raw.sum(axis=1, keepdims=True)

    @classmethod
    def transform(cls, records, p, state):
        from .bag_of_words import BinaryCodes
        vectors = cls._weighted(cls._raw(records, p, state), p, state)
        if p["bits"]:
            codes = BinaryCodes(p["bits"])
            codes.mean_, codes.planes_ = state["code_mean"], state["code_planes"]
            vectors = codes.encode(vectors)
        return vectors

    @staticmethod
    def distances(A, B, p):
        if p["bits"]:
            from .bag_of_words import hamming
            return hamming(A, B).astype(np.float64)
        return cdist(A, B, "cityblock")


def _vocab_state(vocab) -> dict:
    return dict(words=vocab.words_, mean=vocab.mean_, scale=vocab.scale_, sigma=vocab.sigma_,
                log=vocab.log)


def _vocab_from_state(state):
    from .bag_of_words import Vocabulary
    v = Vocabulary(len(state["words"]), log=bool(state["log"]))
    v.words_, v.mean_, v.scale_, v.sigma_ = (state["words"], state["mean"], state["scale"],
                                             float(state["sigma"]))
    return v


class _BoFG:
    @staticmethod
    def _features(rec, p, state):
        from ..descriptors import hks
        from .feature_graphs import hks_extrema
        t = p["feature_time"] / _lambda2(rec)
        F = hks_extrema(rec.mesh.adjacency, hks(rec.basis, t=[t])[:, 0], p["rings"],
                        p["max_features"])
        return F, _point_descriptors(rec, p, state)[F]

    @classmethod
    def fit(cls, records, p):
        from .bag_of_words import Vocabulary
        state = _collection_times(records, p)
        feats = [cls._features(r, p, state) for r in records]
        size = min(p["size"], sum(len(F) for F, _ in feats))
        vocab = Vocabulary(size, log=p["descriptor"] == "hks").fit([X for _, X in feats])
        state.update(_vocab_state(vocab))
        return np.array([cls._spectra(r, f, p, state) for r, f in zip(records, feats)]), state

    @staticmethod
    def _spectra(rec, feat, p, state):
        from ..filters import heat
        from ..kernels.truncated import kernel_rows
        from .feature_graphs import feature_graph_spectra
        F, X = feat
        H = kernel_rows(rec.basis, heat(p["heat_time"] / _lambda2(rec)), F)[:, F]
        theta = _vocab_from_state(state).assign(X)
        return feature_graph_spectra(theta, rec.meta["area"] * 0.5 * (H + H.T)).ravel()

    @classmethod
    def transform(cls, records, p, state):
        return np.array([cls._spectra(r, cls._features(r, p, state), p, state) for r in records])

    @staticmethod
    def distances(A, B, p):
        from .feature_graphs import N_EIG
        a, b = A.reshape(len(A), -1, N_EIG), B.reshape(len(B), -1, N_EIG)
        return np.linalg.norm(a[:, None] - b[None], axis=3).sum(axis=2)


METHOD_IMPL = {"shapedna": _ShapeDNA, "gps": _GPS, "bow": _BoW, "bofg": _BoFG}


# ------------------------------------------------------------------ building
def build_index(folder_or_list, out, method: str = "shapedna", workers: int | None = None,
                scheduler: str | None = None, progress=None, *, k: int = BASIS_DEFAULTS["k"],
                mass: str = BASIS_DEFAULTS["mass"], params: dict | None = None,
                retries: int = 2, security=None) -> Index:
    """Index the meshes of a folder or list file into the folder ``out`` (module docstring).

    Parameters
    ----------
    method : default method of the index (``shapedna``, ``gps``, ``bow``, ``bofg``); its
        descriptors are computed at the end of the build.
    workers, scheduler : run the eigenbases on a local Dask cluster of ``workers`` processes
        or on the cluster at ``scheduler`` (``tls://HOST:PORT``, with ``security`` from
        :func:`specgeo.retrieval.parallel.tls_security`); serially when both are None.
    progress : ``progress(done, total, name)``, called after each computed shape
        (:func:`specgeo.retrieval.parallel.progress_bar` draws a bar).
    k, mass : eigenpairs per shape and mass matrix (changing them recomputes every shape).
    params : ``{method: {parameter: value}}`` overriding :data:`DEFAULTS`, stored in the index.

    Returns the :class:`Index`; ``index.stats`` lists the shapes computed, reused and failed.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if int(k) != k or k < 2:
        raise ValueError(f"k must be an integer ≥ 2, got {k}")
    params = {m: dict(v) for m, v in (params or {}).items()}
    for m, v in params.items():
        if m not in METHODS or set(v) - set(DEFAULTS[m]):
            raise ValueError(f"params must map methods {METHODS} to known parameters; got "
                             f"{m!r}: {sorted(v)}")
    out = Path(out)
    (out / "shapes").mkdir(parents=True, exist_ok=True)
    basis_params = dict(k=int(k), mass=mass)
    sources = list_meshes(folder_or_list)
    entries, tasks, stats = {}, [], {"computed": [], "reused": [], "failed": []}
    for name, path in sources:
        entry = dict(name=name, file=_slug(name) + ".npz", sha256="", status="ok", error="")
        entries[name] = entry
        try:
            data = path.read_bytes()
        except OSError as exc:
            entry.update(status="failed", error=f"{type(exc).__name__}: {exc}")
            stats["failed"].append(name)
            continue
        entry["sha256"] = hashlib.sha256(data).hexdigest()
        if _reusable(out / "shapes" / entry["file"], entry["sha256"], basis_params):
            stats["reused"].append(name)
        else:
            tasks.append((name, (data, path.suffix.lower(), int(k), mass)))
    for name, _ in tasks:
        entries[name]["status"] = "pending"

    def save_index():
        _write_json(out / "index.json", dict(format=FORMAT, method=method, basis=basis_params,
                                             params=params, entries=list(entries.values())))
    try:
        for name, res in parallel.run(compute_record, tasks, workers=workers,
                                      scheduler=scheduler, retries=retries, progress=progress,
                                      security=security):
            entry = entries[name]
            if isinstance(res, Exception) or "error" in res:
                err = res["error"] if isinstance(res, dict) else f"{type(res).__name__}: {res}"
                entry.update(status="failed", error=err)
                stats["failed"].append(name)
                continue
            _save_record(out / "shapes" / entry["file"], res,
                         _meta(name, entry["sha256"], basis_params, res))
            entry.update(status="ok", error="")
            stats["computed"].append(name)
    finally:
        save_index()  # also after an interruption: the shape files are the ground truth
    index = Index(out)
    index.stats = stats
    if index.names:
        index.descriptors(method)
    return index


def query(index_path, mesh_path, top: int = 10, method: str | None = None) -> list[dict]:
    """The ``top`` shapes of the index nearest to a mesh file or an indexed shape's name."""
    return Index(index_path).query(mesh_path, top, method)


def retrieve(folder, labels=None, method: str = "shapedna", plot=None, *, index=None,
             workers: int | None = None, scheduler: str | None = None, progress=None,
             params: dict | None = None, k: int = BASIS_DEFAULTS["k"], security=None) -> dict:
    """Index a folder (in ``index``, else a temporary folder) and evaluate leave-one-out
    retrieval with the labels of ``labels`` (a CSV) or of the file names.

    Returns a JSON-serializable dict: ``nn, first_tier, second_tier, dcg, map`` (means),
    ``distance_matrix`` (list of lists), ``names``, ``labels``, ``recall``, ``precision``,
    ``classes``, ``confusion``, ``failed`` and, when the CSV has a ``category`` column,
    ``categories`` (the same statistics per robustness category).  ``plot`` writes the
    precision–recall curves (overall and per category) to that PNG."""
    from .evaluation import by_category, evaluate, plot_precision_recall
    from .labels import labels_for

    with tempfile.TemporaryDirectory() as tmp:
        idx = build_index(folder, index or tmp, method, workers, scheduler, progress, k=k,
                          params=params and {method: params}, security=security)
        if not idx.names:
            raise InputError(f"{folder}: no shape could be indexed ({len(idx.failed)} failed)")
        D = idx.distance_matrix(method)
    lab = labels_for(idx.names, labels)
    res = evaluate(D, lab)
    out = {k_: res[k_] for k_ in ("nn", "first_tier", "second_tier", "dcg", "map",
                                  "n_queries", "skipped")}
    out.update(method=method, distance_matrix=D.tolist(), names=idx.names, labels=lab,
               recall=res["recall"].tolist(), precision=res["precision"].tolist(),
               classes=res["classes"].tolist(), confusion=res["confusion"].tolist(),
               failed=idx.failed)
    curves = {"all": res}
    if labels is not None:
        try:
            cats = labels_for(idx.names, labels, field="category")
        except ValueError:
            cats = None
        if cats is not None:
            per = by_category(D, lab, cats)
            curves.update(per)
            out["categories"] = {c: {k_: r[k_] for k_ in ("nn", "first_tier", "second_tier",
                                                          "dcg", "map", "n_queries")}
                                 for c, r in per.items() if c != "all"}
    if plot is not None:
        plot_precision_recall(curves, plot, title=f"{method}: {Path(folder).name}")
    return out


__all__ = ["build_index", "query", "retrieve", "Index", "Record", "compute_record",
           "list_meshes", "METHODS", "DEFAULTS"]
