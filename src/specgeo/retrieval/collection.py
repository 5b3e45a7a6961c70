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

The pieces: :mod:`.index_files` (checked files, ``index.json`` validation),
:mod:`.records` (the per-shape work and its shape file), :mod:`.methods` (the four
methods); this module holds the :class:`Index`, :func:`build_index`, :func:`query` and
:func:`retrieve`.
"""

from __future__ import annotations

import hashlib
import json
import tempfile
import warnings
from pathlib import Path

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import IndexFormatError, InputError, SpecgeoWarning
from . import parallel
from .evaluation import by_category, evaluate, plot_precision_recall
from .index_files import (_UNREADABLE, DESCRIPTOR_FORMAT, FORMAT, MESH_SUFFIXES,  # noqa: F401
                          METHODS, RECORD_FORMAT, _read_checked, _slug, _validated,
                          _write_checked, _write_json, arrays_sha256, list_meshes)
from .labels import labels_for
from .methods import DEFAULTS, METHOD_IMPL
from .records import (BASIS_DEFAULTS, Record, _load_record, _meta, _reusable,  # noqa: F401
                      _save_record, compute_record)


class Index:
    """An index folder written by :func:`build_index` (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The index folder (it holds ``index.json`` and ``shapes/``).

    Attributes
    ----------
    names : list of str
        The indexed shapes (relative paths), in order.
    failed : dict
        ``{name: error}`` of the shapes that could not be indexed.
    stats : dict
        After a build: the shapes ``computed``, ``reused`` and ``failed`` by that build.
    method, basis_params, method_params : str, dict, dict
        The index's default method, its eigenbasis parameters (``k``, ``mass``) and the
        stored method parameters.

    Raises
    ------
    FileNotFoundError
        ``path`` holds no ``index.json``.
    IndexFormatError
        ``index.json`` is malformed or points outside the index.
    """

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
            raise InputError(f"method must be one of {METHODS}, got {method!r}")
        p = {**DEFAULTS[method], **(self.method_params.get(method, {}))}
        bad = set(overrides or {}) - set(p)
        if bad:
            raise InputError(f"unknown {method} parameter(s) {sorted(bad)}; "
                             f"known: {sorted(p)}")
        return {**p, **(overrides or {})}

    def labels(self, csv_path=None) -> list[str]:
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
            raise InputError(f"top must be a positive integer, got {top}")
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


@deprecated_signature(keyword_only=("method", "workers", "scheduler", "progress"))
def build_index(folder_or_list, out, *, method: str = "shapedna", workers: int | None = None,
                scheduler: str | None = None, progress=None, k: int = BASIS_DEFAULTS["k"],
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
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    if int(k) != k or k < 2:
        raise InputError(f"k must be an integer ≥ 2, got {k}")
    params = {m: dict(v) for m, v in (params or {}).items()}
    for m, v in params.items():
        if m not in METHODS or set(v) - set(DEFAULTS[m]):
            raise InputError(f"params must map methods {METHODS} to known parameters; got "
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


@deprecated_signature(keyword_only=("top", "method"))
def query(index_path, mesh_path, *, top: int = 10, method: str | None = None) -> list[dict]:
    """The ``top`` shapes of the index nearest to a mesh file or an indexed shape's name.

    Parameters
    ----------
    index_path : str or Path
        The index folder written by :func:`build_index`.
    mesh_path : str or Path
        A mesh file (its descriptor is computed with the index's parameters), or the name
        of an indexed shape (left out of its own answer).
    top : int, default 10
        Number of answers, ≥ 1.
    method : str, optional
        Retrieval method (``shapedna``, ``gps``, ``bow``, ``bofg``); default the index's.

    Returns
    -------
    list of dict
        One per answer, nearest first: ``rank``, ``name``, ``distance``.

    Raises
    ------
    InputError
        An unknown method or a ``top`` that is not a positive integer.
    IndexFormatError
        The index is malformed or a shape file is unreadable.
    """
    return Index(index_path).query(mesh_path, top, method)


@deprecated_signature(keyword_only=("method", "plot"))
def retrieve(folder, labels=None, *, method: str = "shapedna", plot=None, index=None,
             workers: int | None = None, scheduler: str | None = None, progress=None,
             params: dict | None = None, k: int = BASIS_DEFAULTS["k"], security=None) -> dict:
    """Index a folder (in ``index``, else a temporary folder) and evaluate leave-one-out
    retrieval with the labels of ``labels`` (a CSV) or of the file names.

    Parameters
    ----------
    folder : str or Path
        A folder of meshes or a list file, as for :func:`build_index`.
    labels : str or Path, optional
        A labels CSV (columns ``file``, ``label``, optionally ``category``; see
        :mod:`specgeo.retrieval.labels`); default the label of each file name
        (:func:`~specgeo.retrieval.labels.label_from_name`).
    method : str, default "shapedna"
        Retrieval method (``shapedna``, ``gps``, ``bow``, ``bofg``).
    plot : str or Path, optional
        A PNG to write the precision–recall curves to (overall and per category).
    index : str or Path, optional
        Keep the index in this folder (reused by a later call) instead of a temporary one.
    workers, scheduler, progress, k, security
        As for :func:`build_index`.
    params : dict, optional
        ``{parameter: value}`` of ``method``, overriding :data:`DEFAULTS`.

    Returns
    -------
    dict
        JSON-serializable: ``nn, first_tier, second_tier, dcg, map`` (means),
        ``distance_matrix`` (list of lists), ``names``, ``labels``, ``recall``,
        ``precision``, ``classes``, ``confusion``, ``failed`` and, when the CSV has a
        ``category`` column, ``categories`` (the same statistics per robustness category).

    Raises
    ------
    InputError
        An unknown method or parameter, or no shape of ``folder`` could be indexed.
    """

    with tempfile.TemporaryDirectory() as tmp:
        idx = build_index(folder, index or tmp, method=method, workers=workers,
                          scheduler=scheduler, progress=progress, k=k,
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
