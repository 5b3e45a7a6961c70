"""Evaluating registrations and feature matches with exact geodesics ([Zhong] eqs. 5.2.4
and 5.1.8, Zhong's thesis; references §8)."""

from __future__ import annotations

import numpy as np

from ..distances.exact import exact_geodesic, geodesic_matrix
from .._deprecation import deprecated_signature
from ..errors import InputError
from ..mesh.core import Mesh
from .maps import PointMap


@deprecated_signature(keyword_only=("seed",))
def geodesic_distortion(source_mesh: Mesh, target_mesh: Mesh, T: PointMap, n_pairs: int = 300,
                        *, seed: int = 0) -> float:
    """The geodesic distortion of a map (M. Zhong, *Harmonic Shape Analysis: From Fourier
    to Wavelets*, eq. 5.2.4): the mean over ``n_pairs`` random source vertex pairs of
    ``|d_S(s₁, s₂) − d_T(T(s₁), T(s₂))| / d_S(s₁, s₂)`` with exact geodesics.

    Parameters
    ----------
    source_mesh, target_mesh : Mesh
        The two shapes (embedded manifold meshes, for exact geodesics).
    T : PointMap
        The map source → target.
    n_pairs : int, default 300
        Number of random source pairs.
    seed : int, default 0
        Seed of the pairs.

    Returns
    -------
    float
        The mean relative distortion (0 for an isometry).

    Raises
    ------
    InputError
        A map that does not fit the meshes.
    """
    if T.n_source != source_mesh.n_vertices or T.n_target != target_mesh.n_vertices:
        raise InputError(f"{T} does not fit meshes of {source_mesh.n_vertices} and "
                         f"{target_mesh.n_vertices} vertices")
    rng = np.random.default_rng(seed)
    s1 = rng.integers(0, source_mesh.n_vertices, n_pairs)
    s2 = (s1 + rng.integers(1, source_mesh.n_vertices, n_pairs)) % source_mesh.n_vertices
    err = np.empty(n_pairs)
    for i, (a, b) in enumerate(zip(s1, s2)):
        d_s = exact_geodesic(source_mesh, int(a), int(b))
        d_t = exact_geodesic(target_mesh, int(T.indices[a]), int(T.indices[b]))
        err[i] = abs(d_s - d_t) / d_s
    return float(err.mean())


def feature_error(source_mesh: Mesh, target_mesh: Mesh, pairs) -> np.ndarray:
    """The feature error of M. Zhong, *Harmonic Shape Analysis: From Fourier to Wavelets*,
    eq. 5.1.8, for matched features ``pairs`` (p, 2): for each pair i, with j the other
    matched source feature geodesically nearest to i₁, ``|d(i₁, j₁) − d(i₂, j₂)| / ē``
    (ē the source's mean edge length), exact geodesics.

    Parameters
    ----------
    source_mesh, target_mesh : Mesh
        The two shapes.
    pairs : array_like of int, shape (p, 2)
        ``(source vertex, target vertex)`` rows, p ≥ 2.

    Returns
    -------
    numpy.ndarray, shape (p,)
        The error per pair, in mean edge lengths.

    Raises
    ------
    InputError
        ``pairs`` not a (p, 2) array with p ≥ 2.
    """
    p = np.asarray(pairs, np.int64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise InputError("pairs must be a (p, 2) integer array with p ≥ 2")
    ds, dt = geodesic_matrix(source_mesh, p[:, 0]), geodesic_matrix(target_mesh, p[:, 1])
    np.fill_diagonal(ds, np.inf)
    j = np.argmin(ds, axis=1)
    i = np.arange(len(p))
    return np.abs(ds[i, j] - dt[i, j]) / source_mesh.mean_edge_length
