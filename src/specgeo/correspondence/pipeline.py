"""One call from two eigenbases to a dense point map: :func:`match`.

Methods (all return the point map **source → target**):

* ``"hks"`` / ``"wks"`` — nearest neighbour in descriptor space, with the feature distances
  of [Study] (eq. 27 for the HKS, eq. 28 for the WKS); both shapes use the source's time
  or energy grid, so the two descriptors are comparable column by column;
* ``"fmap"`` — a functional map target → source fitted to WKS descriptors
  (:func:`~specgeo.correspondence.fit_functional_map`), with the orientation term of Ren
  et al. 2018 when both meshes are given, converted to the point map;
* ``"icp"`` — ``"fmap"`` refined by spectral ICP;
* ``"zoomout"`` — ``"fmap"`` refined by ZoomOut up to ``k`` eigenfunctions: by default the
  one-sided and the bijective ZoomOut (Ren et al. 2021), keeping the lower-energy map;
* ``"hkc"`` — heat-kernel coordinates from landmark anchors (needs ``landmarks``).

**Scale.** The bases are rescaled to unit area first (:mod:`.scale`): the point map of a
pair is the same in any units, and every default is stated at unit area.

``landmarks`` is a (p, 2) array of (source vertex, target vertex) pairs; for the
functional-map methods they add heat-kernel-map descriptors from each landmark.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import IndexRangeError, InputError
from ..spectrum.basis import Basis
from .fmap import FunctionalMapEnergy
from .maps import FunctionalMap, PointMap, nearest_rows
from .refine import best_zoomout, icp
from .scale import unit_area

METHODS = ("zoomout", "fmap", "icp", "hks", "wks", "hkc")
#: the refinements of ``"zoomout"``: one-sided (Melzi et al. 2019) or bijective (Ren et al. 2021)
REFINEMENTS = ("bijective", "plain", "best")


@dataclass
class Match:
    """The result of :func:`match`.

    Attributes
    ----------
    pointmap : PointMap
        The map **source → target**.
    fmap : FunctionalMap or None
        Functional-map methods only: the map target → source that ``pointmap`` is the dual
        of.
    source_features, target_features : ndarray
        The features whose nearest neighbours gave the map (for the CMC of
        :func:`~specgeo.correspondence.evaluation.match_ranks`) ...
    metric : str or callable
        ... and their distance: a ``cdist`` name or ``metric(A, B, n_neighbors=None)``.
    seconds : float
        Wall time.
    info : dict
        Method details (sizes, refinement energies).
    """

    pointmap: PointMap
    fmap: FunctionalMap | None
    source_features: np.ndarray
    target_features: np.ndarray
    metric: object = "euclidean"
    seconds: float = 0.0
    info: dict = field(default_factory=dict)


def _landmarks(landmarks, source: Basis, target: Basis) -> np.ndarray | None:
    if landmarks is None:
        return None
    lm = np.asarray(landmarks)
    if lm.ndim != 2 or lm.shape[1] != 2 or lm.dtype.kind not in "iu":
        raise InputError("landmarks must be a (p, 2) integer array of (source, target) vertices")
    for col, n, name in ((0, source.n, "source"), (1, target.n, "target")):
        if lm[:, col].min() < 0 or lm[:, col].max() >= n:
            raise IndexRangeError(f"a {name} landmark is out of range [0, {n})")
    return lm.astype(np.int64)


def _nearest(source_features, target_features, metric) -> PointMap:
    """Nearest target row for each source row; ``metric`` is a name or a callable
    ``(A, B, n_neighbors=None) → distances | (indices, distances)`` like the [Study] distances."""
    if callable(metric):
        idx, _ = metric(source_features, target_features, n_neighbors=1)
        return PointMap(idx[:, 0], len(target_features))
    return PointMap(nearest_rows(source_features, target_features), len(target_features))


def descriptor_features(source: Basis, target: Basis, kind: str, k: int, n: int):
    """Comparable ``(source features, target features, metric)`` for ``kind`` ``"hks"`` or
    ``"wks"`` on the first k eigenpairs: both shapes on the source's time / energy grid of
    n values, with the [Study] feature distance as ``metric(A, B, n_neighbors=None)``."""
    from .. import descriptors as D

    s, t = unit_area(source).truncate(k), unit_area(target).truncate(k)
    if kind == "hks":
        times = D.hks_times(s.eigenvalues, n)
        fs, ft = D.hks(s, times), D.hks(t, times)
        tr_s, tr_t = D.heat_trace(s, times), D.heat_trace(t, times)
        metric = lambda a, b, **kw: D.hks_distance(a, b, times, tr_s, tr_t, **kw)  # noqa: E731
    else:
        energies, sigma = D.wks_energies(s.eigenvalues, n)
        fs, ft = D.wks(s, energies, sigma=sigma), D.wks(t, energies, sigma=sigma)
        metric = lambda a, b, **kw: D.wks_distance(a, b, energies, **kw)  # noqa: E731
    return fs, ft, metric


def _samples(basis: Basis, mesh, count: int, seed: int) -> np.ndarray:
    """Fitting samples: farthest points of the mesh's vertices, else area-weighted random."""
    from .sampling import area_weighted_samples, farthest_point_samples

    if mesh is not None:
        return farthest_point_samples(mesh.vertices, count)
    return area_weighted_samples(basis.mass, count, seed)


def _check_mesh(mesh, basis: Basis, name: str):
    if mesh is not None and mesh.n_vertices != basis.n:
        raise InputError(f"the {name} mesh has {mesh.n_vertices} vertices, its basis {basis.n}")


@deprecated_signature(keyword_only=("method", "k"))
def match(source: Basis, target: Basis, *, method: str = "zoomout", k: int | None = None,
          k_init: int = 20, landmarks=None, n_descriptors: int = 100, descriptor: str = "wks",
          commutativity_weight: float = 1.0, zoomout_step: int = 1,
          hkc_time: float | None = None, source_mesh=None, target_mesh=None,
          orientation_weight: float = 0.1, refine: str = "best",
          n_samples: int | None = 1000) -> Match:
    """Dense correspondence source → target from the two shapes' eigenbases.

    Parameters
    ----------
    source, target : Basis
        The eigenbases.  Both are rescaled to unit area first
        (:func:`~specgeo.correspondence.scale.unit_area`), so the point map does not depend
        on the units of either shape and every default below is stated at unit area.
    method : str
        One of :data:`METHODS` (module docstring).
    k : int
        Eigenpairs of the final map (default: all the bases hold, at most 100).
    k_init : int
        Size of the functional map fitted to descriptors before ICP / ZoomOut.
    landmarks : (p, 2) int array
        (source vertex, target vertex) pairs.
    n_descriptors : int
        Number of HKS times / WKS energies.
    descriptor : ``"wks"`` or ``"hks"`` (scaled)
        Descriptors of the functional map.
    commutativity_weight, orientation_weight : float
        Weights of the descriptor-commutativity and orientation terms of
        :func:`~specgeo.correspondence.fit_functional_map`; the orientation term (Ren et al.
        2018) needs ``source_mesh`` and ``target_mesh`` and is skipped without them.
    zoomout_step : int
        Increment of k in ZoomOut.
    hkc_time : float
        Diffusion time of ``"hkc"`` (default: the geometric mean of the HKS range).
    source_mesh, target_mesh : Mesh
        The meshes of the bases, consistently oriented (outward normals): they enable the
        orientation term and farthest-point samples.
    refine : ``"best"``, ``"bijective"`` or ``"plain"``
        ZoomOut with the bijectivity term of Ren et al. 2021, the one-sided ZoomOut, or
        both, keeping the map whose induced k_init × k_init functional map has the lower
        fitted energy (descriptors, Laplacian, commutativity, orientation), measured on the
        first dense point map of each (:func:`~specgeo.correspondence.refine.best_zoomout`;
        only the winner is finished): the bijective one repairs discontinuities but can
        inherit a partial flip of its reverse start, the plain one can stay in a twisted
        solution, and the energy tells which (``info["refine_energies"]``).
    n_samples : int or None
        ZoomOut and ICP fit their maps on this many vertices of each shape (farthest points
        with meshes, else area-weighted random) and compute the dense map at the end;
        ``None`` fits on every vertex.

    Returns
    -------
    Match
        ``fmap`` is expressed in the given bases (not the unit-area copies).

    Raises
    ------
    ValueError
        On an unknown method or refinement, ``k`` outside the bases, bad landmarks or meshes
        that do not fit their bases.

    The defaults (k_init = 20, commutativity 1, orientation 0.1, the best of both
    refinements on 1 000 farthest-point samples) are those measured best on FAUST pairs
    (docs/correspondence.md).
    """
    from .. import descriptors as D

    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    if refine not in REFINEMENTS:
        raise InputError(f"refine must be one of {REFINEMENTS}, got {refine!r}")
    kmax = min(source.k, target.k)
    k = min(kmax, 100) if k is None else k
    if not 3 <= k <= kmax:
        raise InputError(f"k = {k} must be in [3, {kmax}] (the bases hold {source.k} and "
                         f"{target.k} eigenpairs)")
    _check_mesh(source_mesh, source, "source")
    _check_mesh(target_mesh, target, "target")
    lm = _landmarks(landmarks, source, target)
    t0 = time.perf_counter()
    areas = (float(source.mass.sum()), float(target.mass.sum()))
    source, target = unit_area(source), unit_area(target)
    info = {"method": method, "k": k, "areas": areas}

    if method in ("hks", "wks"):
        fs, ft, metric = descriptor_features(source, target, method, k, n_descriptors)
        T = _nearest(fs, ft, metric)
        return Match(T, None, fs, ft, metric, time.perf_counter() - t0, info)

    if method == "hkc":
        if lm is None or len(lm) < 3:
            raise InputError("method 'hkc' needs at least 3 landmark pairs")
        s, t = source.truncate(k), target.truncate(k)
        times = D.hks_times(s.eigenvalues, 2)          # default: their geometric mean
        tau = float(np.sqrt(times.prod())) if hkc_time is None else hkc_time
        fs = D.heat_kernel_coordinates(s, lm[:, 0], tau)
        ft = D.heat_kernel_coordinates(t, lm[:, 1], tau)
        fs, ft = np.log(np.maximum(fs, 1e-300)), np.log(np.maximum(ft, 1e-300))
        info["t"] = tau
        return Match(_nearest(fs, ft, "euclidean"), None, fs, ft, "euclidean",
                     time.perf_counter() - t0, info)

    k0 = min(k_init, k)
    # the functional map target → source, whose dual point map is source → target
    if descriptor == "wks":
        ds, dt, _ = descriptor_features(source, target, "wks", k, n_descriptors)
    elif descriptor == "hks":
        times = D.hks_times(source.truncate(k).eigenvalues, n_descriptors)
        dt = D.hks(target.truncate(k), times, scaled=True)
        ds = D.hks(source.truncate(k), times, scaled=True)
    else:
        raise InputError(f"descriptor must be 'wks' or 'hks', got {descriptor!r}")
    if lm is not None:
        times = D.hks_times(source.truncate(k).eigenvalues, 10)
        dt = np.hstack([dt] + [D.heat_kernel_map(target, int(b), times) for b in lm[:, 1]])
        ds = np.hstack([ds] + [D.heat_kernel_map(source, int(a), times) for a in lm[:, 0]])
    oriented = source_mesh is not None and target_mesh is not None and orientation_weight > 0
    energy = FunctionalMapEnergy(target, source, dt, ds, k=k0,
                                 commutativity_weight=commutativity_weight,
                                 orientation_weight=orientation_weight if oriented else 0.0,
                                 source_mesh=target_mesh, target_mesh=source_mesh)
    C = FunctionalMap(energy.solve())
    samples = None
    if n_samples is not None and method in ("icp", "zoomout"):
        samples = (_samples(target, target_mesh, n_samples, 0),
                   _samples(source, source_mesh, n_samples, 1))
    if method == "icp":
        C, T = icp(C, target, source, samples=samples)
    elif method == "zoomout":
        # the fitted objective at k_init of the point map each refinement ends with (on
        # the samples); only the winner is carried to every vertex
        (C, T), info["refine_energies"] = best_zoomout(
            C, target, source, k, energy.value, step=zoomout_step, samples=samples,
            modes=("plain", "bijective") if refine == "best" else (refine,))
    else:
        T = C.to_pointmap(target, source)
    kt, ks = C.k_source, C.k_target
    fs = source.eigenvectors[:, :ks]
    ft = target.eigenvectors[:, :kt] @ C.C.T
    info.update(k_init=k0, descriptor=descriptor, commutativity_weight=commutativity_weight,
                orientation_weight=orientation_weight if oriented else 0.0,
                refine=refine if method == "zoomout" else None,
                n_samples=None if samples is None else n_samples)
    # C between the unit-area bases → C between the given ones (target → source)
    C = FunctionalMap(np.sqrt(areas[0] / areas[1]) * C.C)
    return Match(T, C, fs, ft, "euclidean", time.perf_counter() - t0, info)
