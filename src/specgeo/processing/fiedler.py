"""The Fiedler vector and what it orders and cuts (references §7; [Zhong] §3.2).

* :func:`fiedler_vector` — φ₂, the eigenfunction of the first non-zero eigenvalue: one
  oscillation over the whole shape (on a rectangle ``[0, a]×[0, b]``, a > b, it is
  ``cos(πx/a)``);
* :func:`fiedler_order` — vertices sorted by φ₂, a streaming order (Isenburg & Lindstrom
  2005) with a narrow front, measured by :func:`front_widths`; :func:`reorder` applies it;
* :func:`spectral_bisection` — the nodal cut ``φ₂ > 0`` (or the balanced cut at its median);
* :func:`segment` — k-way segmentation: k-means (scikit-learn) on the spectral embedding
  ``(φ_i/√λ_i)_{i=2..k+1}`` (commute-time coordinates).
"""

from __future__ import annotations

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import InputError, OperatorError
from ..filters import commute_time
from ..kernels.truncated import embedding, zero_modes
from ..mesh.core import Mesh
from ..operators.base import Operator
from ..operators.cotangent import cotan_laplacian
from ..spectrum import Basis, eigenbasis
from ._common import check_k


def _basis(mesh, k: int, op: Operator | None, basis: Basis | None) -> Basis:
    if basis is None:
        if not isinstance(mesh, Mesh):
            raise TypeError(f"expected a Mesh, got {type(mesh).__name__}")
        basis = eigenbasis(op if op is not None else cotan_laplacian(mesh), k)
    elif basis.k < k:
        raise InputError(f"the basis has {basis.k} eigenpairs, {k} are needed")
    nz = zero_modes(basis)
    if nz != 1:
        raise OperatorError(f"the operator has {nz} zero eigenvalues: the shape has {nz} "
                            "connected components (or none, Dirichlet); split it first")
    return basis


def fiedler_vector(mesh: Mesh, *, op: Operator | None = None,
                   basis: Basis | None = None) -> np.ndarray:
    """The Fiedler vector φ₂ (Fiedler, "Algebraic connectivity of graphs", Czech. Math. J.
    1973) of the cotangent Laplacian (or of ``op`` / ``basis``); connected shapes only.

    Parameters
    ----------
    mesh : Mesh
    op : Operator, optional
        The operator (default: the cotangent Laplacian of the mesh).
    basis : Basis, optional
        Eigenpairs already computed (then ``op`` is not needed).

    Returns
    -------
    (n,) ndarray

    Raises
    ------
    OperatorError
        If the shape is not connected (more than one zero mode).
    """
    return _basis(mesh, 2, op, basis).eigenvectors[:, 1].copy()


def fiedler_order(mesh: Mesh, *, op: Operator | None = None,
                  basis: Basis | None = None) -> np.ndarray:
    """Vertex indices sorted by the Fiedler vector (a streaming order; Isenburg & Lindstrom,
    "Streaming meshes", IEEE Visualization 2005).

    Parameters
    ----------
    mesh : Mesh
    op : Operator, optional
        The operator (default: the cotangent Laplacian of the mesh).
    basis : Basis, optional
        Eigenpairs already computed (then ``op`` is not needed).

    Returns
    -------
    (n,) ndarray of int
    """
    return np.argsort(fiedler_vector(mesh, op=op, basis=basis), kind="stable")


def _order(mesh: Mesh, order) -> np.ndarray:
    o = np.asarray(order)
    if o.shape != (mesh.n_vertices,) or not np.array_equal(np.sort(o), np.arange(len(o))):
        raise InputError(f"order must be a permutation of the {mesh.n_vertices} vertices")
    return o


def front_widths(mesh: Mesh, order) -> np.ndarray:
    """Front width after each vertex of ``order`` is streamed: the number of streamed vertices
    that still have an unstreamed neighbour.  Its maximum is the vertex separation of the
    order; a good streaming order keeps it small.

    Parameters
    ----------
    mesh : Mesh
    order : (n,) array_like of int
        A permutation of the vertices.

    Returns
    -------
    (n,) ndarray of int
    """
    o = _order(mesh, order)
    pos = np.empty(len(o), np.int64)
    pos[o] = np.arange(len(o))
    e = mesh.edges
    last = pos.copy()
    np.maximum.at(last, e[:, 0], pos[e[:, 1]])
    np.maximum.at(last, e[:, 1], pos[e[:, 0]])
    delta = np.zeros(len(o) + 1, np.int64)             # active on [pos, last)
    np.add.at(delta, pos, 1)
    np.add.at(delta, last, -1)
    return np.cumsum(delta)[:-1]


def reorder(mesh: Mesh, order) -> Mesh:
    """The mesh with its vertices in ``order`` and its faces sorted by the arrival of their last
    vertex (the order a streaming reader can emit them).

    Parameters
    ----------
    mesh : Mesh
    order : (n,) array_like of int
        A permutation of the vertices.

    Returns
    -------
    Mesh
    """
    o = _order(mesh, order)
    pos = np.empty(len(o), np.int64)
    pos[o] = np.arange(len(o))
    faces = pos[mesh.faces]
    return Mesh(mesh.vertices[o], faces[np.argsort(faces.max(axis=1), kind="stable")])


@deprecated_signature(keyword_only=("balanced",))
def spectral_bisection(mesh: Mesh, *, balanced: bool = False, op: Operator | None = None,
                       basis: Basis | None = None) -> np.ndarray:
    """A two-way cut: ``φ₂ > 0`` (the nodal domains of the Fiedler vector) or, with
    ``balanced=True``, ``φ₂`` above its median (two halves of equal vertex count).

    Parameters
    ----------
    mesh : Mesh
    balanced : bool
    op : Operator, optional
        The operator (default: the cotangent Laplacian of the mesh).
    basis : Basis, optional
        Eigenpairs already computed (then ``op`` is not needed).

    Returns
    -------
    (n,) ndarray of bool
    """
    f = fiedler_vector(mesh, op=op, basis=basis)
    return f > (np.median(f) if balanced else 0.0)


@deprecated_signature(renamed={"random_state": "seed"})
def segment(mesh: Mesh, n_segments: int, k: int | None = None, *, op: Operator | None = None,
            basis: Basis | None = None, seed: int = 0) -> np.ndarray:
    """k-way segmentation by k-means (scikit-learn) on the commute-time embedding
    ``(φ_i/√λ_i)_{i=2..k+1}``, initialized by k-means++ with ``seed`` and 10 restarts.

    Parameters
    ----------
    mesh : Mesh
    n_segments : int
    k : int, optional
        Embedding dimension (default ``n_segments``).
    op : Operator, optional
        The operator (default: the cotangent Laplacian of the mesh).
    basis : Basis, optional
        Eigenpairs already computed (then ``op`` is not needed).
    seed : int

    Returns
    -------
    (n,) ndarray of int
        Labels in ``0..n_segments−1``.

    Raises
    ------
    InputError
        On a non-positive count.
    """
    from sklearn.cluster import KMeans

    c = check_k(n_segments, "n_segments")
    k = c if k is None else check_k(k)
    b = _basis(mesh, k + 1, op, basis)
    x = embedding(b.truncate(k + 1), commute_time(), start=1)
    return KMeans(n_clusters=c, n_init=10, random_state=seed).fit_predict(x)


__all__ = ["fiedler_vector", "fiedler_order", "front_widths", "reorder", "spectral_bisection",
           "segment"]
