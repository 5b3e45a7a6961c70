"""Explicit mesh repair: merge duplicate vertices, drop degenerate / duplicate faces,
unreferenced vertices and small components, orient faces consistently.

:func:`repair` never modifies its input; it returns a :class:`RepairResult` with the new
mesh, index maps back to the input and a log of every change.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..errors import MeshError
from .core import Mesh
from .report import degenerate_faces, duplicate_faces, orientation_solve

__all__ = ["RepairResult", "repair", "orient_faces"]


@dataclass
class RepairResult:
    """Result of :func:`repair`.

    Attributes
    ----------
    mesh : Mesh
        The repaired mesh.
    vertex_map : numpy.ndarray of int, shape (n',)
        ``vertex_map[i]``: the input vertex the new vertex ``i`` came from
        (``mesh.vertices == input.vertices[vertex_map]``).
    old_to_new : numpy.ndarray of int, shape (n,)
        ``old_to_new[j]``: the new index of input vertex ``j`` (a merged duplicate maps to its
        representative), -1 if removed.
    face_map : numpy.ndarray of int, shape (m',)
        ``face_map[k]``: the input face of new face ``k``.
    log : list of str
        One line per change.
    n_flipped : int
        Faces flipped by ``orient=True``.
    """

    mesh: Mesh
    vertex_map: np.ndarray
    old_to_new: np.ndarray
    face_map: np.ndarray
    log: list[str] = field(default_factory=list)
    n_flipped: int = 0


def _flip_rows(faces: np.ndarray, lengths, flip: np.ndarray):
    f = faces.copy()
    f[flip] = f[flip][:, [0, 2, 1]]
    if lengths is not None:  # the lengths opposite corners 1 and 2 swap with the corners
        lengths = lengths.copy()
        lengths[flip] = lengths[flip][:, [0, 2, 1]]
    return f, lengths


def orient_faces(mesh: Mesh) -> tuple[Mesh, int]:
    """Make face orientation consistent per connected patch; returns (mesh, n_flipped).

    Patches are connected through manifold edges.  Each patch keeps the orientation of the
    majority of its faces, except that closed patches are oriented to enclose positive signed
    volume.  Non-orientable patches (Möbius) stay inconsistent along a cut.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh (intrinsic ``face_lengths`` follow their faces).

    Returns
    -------
    mesh : Mesh
        The same vertices with consistently oriented faces.
    n_flipped : int
        Number of faces flipped.
    """
    flip, _, _ = orientation_solve(mesh)
    f, fl = _flip_rows(mesh.faces, mesh.face_lengths, flip)
    return Mesh(mesh.vertices, f, fl), int(flip.sum())


def _merge_map(v: np.ndarray, tol: float) -> np.ndarray:
    """Representative (lowest original index) of each vertex's duplicate cluster."""
    n = len(v)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    if tol == 0:
        _, first, inv = np.unique(v + 0.0, axis=0, return_index=True, return_inverse=True)
        return first[inv.ravel()].astype(np.int64)
    pairs = cKDTree(v).query_pairs(tol, output_type="ndarray")
    g = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, lab = connected_components(g, directed=False)
    rep = np.full(lab.max() + 1, n)
    np.minimum.at(rep, lab, np.arange(n))
    return rep[lab].astype(np.int64)


def _plural(k: int, word: str) -> str:
    if k == 1:
        return f"{k} {word}"
    return f"{k} {word[:-6] + 'vertices' if word.endswith('vertex') else word + 's'}"


def repair(mesh: Mesh, *, merge_duplicate_vertices: bool = True, tol: float = 0.0,
           remove_degenerate: bool = True, remove_duplicate_faces: bool = True,
           remove_unreferenced: bool = True, keep: str = "all", orient: bool = False
           ) -> RepairResult:
    """Clean ``mesh``; the steps run in the order of the keyword arguments.

    Parameters
    ----------
    mesh : Mesh
        The mesh to clean.
    merge_duplicate_vertices, tol
        Merge vertices closer than ``tol`` (exact duplicates for ``tol=0``) into the one with
        the lowest index; faces that collapse are dropped.
    remove_degenerate
        Drop faces with area <= 1e-12·bbox_diagonal².
    remove_duplicate_faces
        Drop faces whose vertex set repeats an earlier face (the first copy stays).
    remove_unreferenced
        Drop vertices no face uses.
    keep
        ``'all'`` or ``'largest'`` (the connected component with the most vertices).
    orient
        Orient faces consistently (see :func:`orient_faces`).

    Returns
    -------
    RepairResult
        The clean mesh, the vertex and face maps and the log.

    Raises
    ------
    ValueError
        An unknown ``keep`` or a negative ``tol``.
    """
    if keep not in ("all", "largest"):
        raise ValueError(f"keep must be 'all' or 'largest', got {keep!r}")
    if not tol >= 0:
        raise ValueError(f"tol must be >= 0, got {tol!r}")
    v, n = mesh.vertices, mesh.n_vertices
    f, fmap = mesh.faces, np.arange(mesh.n_faces)
    lengths = mesh.face_lengths
    log: list[str] = []

    def drop(mask, what):
        nonlocal f, fmap, lengths
        k = int(mask.sum())
        if k:
            f, fmap = f[~mask], fmap[~mask]
            lengths = None if lengths is None else lengths[~mask]
            log.append(f"removed {_plural(k, 'face')} {what}")

    rep = np.arange(n)
    if merge_duplicate_vertices:
        rep = _merge_map(v, tol)
        k = int((rep != np.arange(n)).sum())
        if k:
            kept = len(np.unique(rep[rep != np.arange(n)]))
            log.append(f"merged {_plural(k, 'duplicate vertex')} into {_plural(kept, 'vertex')} "
                       + ("with equal coordinates" if tol == 0 else f"closer than tol={tol:g}"))
            f = rep[f]
            s = np.sort(f, axis=1)
            drop((s[:, 1:] == s[:, :-1]).any(axis=1), "that collapsed when merging vertices")
    if remove_degenerate:
        drop(degenerate_faces(Mesh(v, f, lengths)), "with (near-)zero area")
    if remove_duplicate_faces:
        drop(duplicate_faces(f), "duplicating an earlier face")
    dropped_comp = np.zeros(n, dtype=bool)
    if keep == "largest" and len(f):
        lab = Mesh(v, f).component_labels
        sizes = np.bincount(lab[lab >= 0])
        if len(sizes) > 1:
            big = int(np.argmax(sizes))
            dropped_comp = (lab >= 0) & (lab != big)
            before = len(f)
            drop(lab[f[:, 0]] != big, "")
            log[-1] = (f"kept the largest of {len(sizes)} components ({sizes[big]} vertices); "
                       f"removed {_plural(before - len(f), 'face')} and "
                       f"{_plural(int(dropped_comp.sum()), 'vertex')}")
    n_flipped = 0
    if orient and len(f):
        flip, _, conflicts = orientation_solve(Mesh(v, f, lengths))
        f, lengths = _flip_rows(f, lengths, flip)
        n_flipped = int(flip.sum())
        if n_flipped:
            log.append(f"flipped {_plural(n_flipped, 'face')} to orient consistently")
        if conflicts:
            log.append(f"{_plural(conflicts, 'edge')} stay inconsistent (non-orientable part)")
    used = np.zeros(n, dtype=bool)
    used[f.ravel()] = True
    alive = (rep == np.arange(n)) & ~dropped_comp
    keep_v = used if remove_unreferenced else alive
    k = int((alive & ~used).sum()) if remove_unreferenced else 0
    if k:
        log.append(f"removed {_plural(k, 'unreferenced vertex')}")
    vertex_map = np.flatnonzero(keep_v)
    compact = np.full(n, -1, dtype=np.int64)
    compact[vertex_map] = np.arange(len(vertex_map))
    new = Mesh(v[vertex_map], compact[f], lengths)
    return RepairResult(mesh=new, vertex_map=vertex_map, old_to_new=compact[rep],
                        face_map=fmap, log=log, n_flipped=n_flipped)


def partial_shape(mesh: Mesh, keep) -> tuple[Mesh, np.ndarray]:
    """The part of ``mesh`` made of the faces whose three vertices are in ``keep`` (a
    boolean mask or indices); returns it and, for each of its vertices, the index of
    that vertex in ``mesh`` (the ground-truth correspondence).

    Parameters
    ----------
    mesh : Mesh
        The full mesh.
    keep : array_like of bool, shape (n,), or of int
        The kept vertices.

    Returns
    -------
    part : Mesh
        The faces of ``mesh`` with three kept vertices, and the vertices they use.
    vertices : numpy.ndarray of int
        For each vertex of ``part``, its index in ``mesh``.

    Raises
    ------
    MeshError
        The kept vertices span no face.
    """
    mask = np.zeros(mesh.n_vertices, bool)
    mask[np.asarray(keep)] = True
    faces = mesh.faces[mask[mesh.faces].all(axis=1)]
    if len(faces) == 0:
        raise MeshError("the kept vertices span no face")
    used = np.unique(faces)
    remap = -np.ones(mesh.n_vertices, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return Mesh(mesh.vertices[used], remap[faces]), used
