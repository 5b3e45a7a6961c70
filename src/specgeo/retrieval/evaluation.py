"""Retrieval statistics of a distance matrix (Shilane, Min, Kazhdan, Funkhouser 2004, the
Princeton Shape Benchmark measures; references §9).

For a query ``q`` of class ``C`` the database is every other shape, ranked by increasing
distance (ties keep index order); the ``R = |C| − 1`` other members of ``C`` are relevant:

* **NN**  1 if the first retrieved shape is relevant;
* **first / second tier**  the fraction of the R relevant shapes among the first R / 2R;
* **DCG**  ``Σ_i G_i / log₂ i`` (``G_i`` = 1 for a relevant i-th shape, the first term
  undivided), normalized by its ideal value ``1 + Σ_{j=2}^{R} 1/log₂ j``;
* **AP**  the mean of the precisions at the ranks of the relevant shapes; **mAP** its mean
  over the queries;
* **precision–recall**  precision at recall ``j/R``, interpolated
  (``P(r) = max_{r' ≥ r} P(r')``) at the recall levels ``0, 0.05, …, 1``, averaged;
* **confusion**  counts of (true class, class of the nearest neighbour).

Queries whose class has no other member have no relevant shape; they are left out and
counted in ``"skipped"``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..errors import IndexRangeError, InputError
from ..io_safety import atomic_path, atomic_write

RECALL = np.linspace(0.0, 1.0, 21)
SUMMARY = ("nn", "first_tier", "second_tier", "dcg", "map")


def _check(distances, labels, queries):
    D = np.asarray(distances, dtype=np.float64)
    lab = np.asarray(labels)
    if D.ndim != 2 or D.shape[0] != D.shape[1]:
        raise InputError(f"distances must be a square (n, n) matrix, got {D.shape}")
    if lab.shape != (len(D),):
        raise InputError(f"labels must have one entry per shape ({len(D)}), got {lab.shape}")
    if np.isnan(D).any():
        raise InputError("distances contain NaN")
    q = np.arange(len(D)) if queries is None else np.asarray(queries)
    if q.dtype == bool:
        if q.shape != (len(D),):
            raise InputError("a boolean query mask needs one entry per shape")
        q = np.flatnonzero(q)
    if q.dtype.kind not in "iu" or (len(q) and (q.min() < 0 or q.max() >= len(D))):
        raise IndexRangeError("queries must be shape indices in range (or a boolean mask)")
    return D, lab, q


def evaluate(distances, labels, queries=None) -> dict:
    """Retrieval statistics of a distance matrix (Shilane et al., "The Princeton shape
    benchmark", SMI 2004: NN, tiers, DCG; mAP and precision–recall).

    Parameters
    ----------
    distances : (n, n) array_like
        Rows are queries, columns the database.
    labels : (n,) array_like
        Class of each shape.
    queries : array_like of int or (n,) bool, optional
        The evaluated queries (default every shape).

    Returns
    -------
    dict
        ``nn, first_tier, second_tier, dcg, map`` (means over the queries), ``per_query``
        (the same five arrays, one entry per evaluated query, and ``query``, their indices),
        ``recall`` and ``precision`` (the averaged interpolated curve), ``classes`` and
        ``confusion`` (rows: true class, columns: class of the nearest neighbour),
        ``n_queries`` and ``skipped``.

    Raises
    ------
    InputError
        On a non-square or NaN matrix or labels that do not fit it.
    IndexRangeError
        On a query index outside ``[0, n)``.
    """
    D, lab, q = _check(distances, labels, queries)
    classes = np.unique(lab)
    cls = np.searchsorted(classes, lab)
    rows = {k: [] for k in SUMMARY + ("query",)}
    prec_curves, confusion, skipped = [], np.zeros((len(classes),) * 2, int), 0
    for i in q:
        others = np.delete(np.arange(len(D)), i)
        order = others[np.argsort(D[i, others], kind="stable")]
        rel = cls[order] == cls[i]
        R = int(rel.sum())
        if R == 0:
            skipped += 1
            continue
        confusion[cls[i], cls[order[0]]] += 1
        hits = np.cumsum(rel)
        ranks = np.flatnonzero(rel) + 1
        discount = np.ones(len(rel))
        discount[1:] = 1.0 / np.log2(np.arange(2, len(rel) + 1))
        rows["nn"].append(float(rel[0]))
        rows["first_tier"].append(hits[R - 1] / R)
        rows["second_tier"].append(hits[min(2 * R, len(rel)) - 1] / R)
        rows["dcg"].append(float((rel * discount).sum() / discount[:R].sum()))
        rows["map"].append(float(np.mean(np.arange(1, R + 1) / ranks)))
        rows["query"].append(int(i))
        # precision at each recall j/R, interpolated at the standard levels
        p, r = np.arange(1, R + 1) / ranks, np.arange(1, R + 1) / R
        best = np.maximum.accumulate(p[::-1])[::-1]  # max precision at recall ≥ r_j
        idx = np.searchsorted(r, RECALL - 1e-12)
        prec_curves.append(best[np.minimum(idx, R - 1)])
    per_query = {k: np.asarray(v) for k, v in rows.items()}
    out = {k: float(per_query[k].mean()) if len(per_query[k]) else float("nan")
           for k in SUMMARY}
    curve = np.mean(prec_curves, axis=0) if prec_curves else np.full(len(RECALL), np.nan)
    out.update(per_query=per_query, recall=RECALL.copy(), precision=curve,
               classes=classes, confusion=confusion, n_queries=len(per_query["query"]),
               skipped=skipped)
    return out


def by_category(distances, labels, categories) -> dict[str, dict]:
    """:func:`evaluate` once per robustness category: the queries are the shapes of that
    category, the database every shape (the SHREC'10 robust retrieval protocol); plus "all".

    Parameters
    ----------
    distances : (n, n) array_like
    labels : (n,) array_like
        Class of each shape.
    categories : (n,) array_like
        Category of each shape (e.g. ``null``, ``noise``, ``holes``).

    Returns
    -------
    dict
        ``{category: evaluate(...)}`` and ``"all"``.
    """
    cat = np.asarray(categories)
    out = {c: evaluate(distances, labels, cat == c) for c in dict.fromkeys(cat.tolist())}
    out["all"] = evaluate(distances, labels)
    return out


def write_csv(path, results: dict, key: str = "category") -> Path:
    """One row per entry of ``results`` (``{name: evaluate(...) output}``): the summary
    statistics, the number of queries and the interpolated precision curve."""
    path = Path(path)
    with atomic_write(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([key, *SUMMARY, "n_queries"] + [f"p@r{r:.2f}" for r in RECALL])
        for name, res in results.items():
            w.writerow([name] + [f"{res[k]:.6f}" for k in SUMMARY] + [res["n_queries"]]
                       + [f"{p:.6f}" for p in res["precision"]])
    return path


def write_queries_csv(path, result: dict, names) -> Path:
    """The per-query statistics of one :func:`evaluate` output, one row per query."""
    path = Path(path)
    pq = result["per_query"]
    with atomic_write(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["query", *SUMMARY])
        for j, i in enumerate(pq["query"]):
            w.writerow([names[i]] + [f"{pq[k][j]:.6f}" for k in SUMMARY])
    return path


def plot_precision_recall(results: dict, path=None, title: str | None = None):
    """Precision–recall curves of several evaluations (``{name: evaluate(...)}``) as a PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 4.5), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for name, res in results.items():
        ax.plot(res["recall"], res["precision"], marker=".",
                label=f"{name} (mAP {res['map']:.2f}, NN {res['nn']:.2f})")
    ax.set(xlabel="recall", ylabel="precision", xlim=(0, 1), ylim=(0, 1.02), title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    if path is not None:
        with atomic_path(path) as tmp:
            fig.savefig(tmp)
    return fig


def plot_distance_matrix(distances, labels, path=None, title: str | None = None):
    """The distance matrix as an image, rows and columns grouped by label."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    D, lab, _ = _check(distances, labels, None)
    order = np.argsort(lab, kind="stable")
    fig = Figure(figsize=(6.5, 5.5), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    im = ax.imshow(D[np.ix_(order, order)], cmap="viridis", interpolation="nearest")
    fig.colorbar(im, ax=ax, shrink=0.85)
    cuts = np.flatnonzero(lab[order][1:] != lab[order][:-1]) + 0.5
    for c in cuts:
        ax.axhline(c, color="w", lw=0.6)
        ax.axvline(c, color="w", lw=0.6)
    edges = np.concatenate([[-0.5], cuts, [len(D) - 0.5]])
    mids = 0.5 * (edges[1:] + edges[:-1])
    names = [str(lab[order][int(np.ceil(e + 0.5))]) for e in edges[:-1]]
    ax.set_xticks(mids, names, rotation=90, fontsize=7)
    ax.set_yticks(mids, names, fontsize=7)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    if path is not None:
        with atomic_path(path) as tmp:
            fig.savefig(tmp)
    return fig


__all__ = ["evaluate", "by_category", "write_csv", "write_queries_csv",
           "plot_precision_recall", "plot_distance_matrix", "RECALL", "SUMMARY"]
