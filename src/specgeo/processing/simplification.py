"""Mesh simplification and what it does to the low spectrum (references §7; [Tutorial]
"spectral mesh simplification"; Garland & Heckbert 1997; Lescoat et al. 2020).

* :func:`qem_decimate` — quadric-error edge collapses by the maintained ``fast-simplification``
  library (Fast-Quadric-Mesh-Simplification), with the fine → coarse vertex map.
* :func:`spectral_decimate` — edge collapses ordered by the change they make to the low
  spectrum, in the spirit of Lescoat, Liu, Thiery, Jacobson, Boubekeur & Ovsjanikov, "Spectral
  mesh simplification" (2020).  Each coarse vertex v stands for a cluster of fine vertices,
  with the cluster mass ``M_v`` and the mass-weighted mean ``F_v`` of the first k fine
  eigenfunctions (the restriction ``R F``).  The fine eigenfunctions satisfy
  ``L F = M F Λ``; the coarse cotangent operator should too, so every coarse vertex carries
  the commutation error

      e_v = M_v Σ_i ((L_c R F)_{v,i} / M_v − λ_i (R F)_{v,i})² / λ_i²

  (each eigenfunction relative to its own eigenvalue), and the cost of collapsing an edge is
  the change of Σ e_v over the vertices it touches.  The new vertex is placed by the quadric
  error (best of the QEM optimum, the two end points and the midpoint).  Collapses must keep
  the surface manifold (link condition), must not flip a face, and never touch the boundary.
* :func:`spectrum_change` — relative errors of the first k non-zero eigenvalues of the coarse
  cotangent operator and the principal angles between the fine eigenspace and the coarse one
  prolonged to the fine vertices (piecewise constant over the collapse clusters), in the
  inner product of the fine lumped mass.
"""

from __future__ import annotations

import heapq
from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

from .._deprecation import deprecated_signature
from ..errors import InputError
from ..mesh.core import Mesh
from ..operators.cotangent import cotan_laplacian
from ..spectrum import eigenbasis
from ._common import check_k


def _mesh(mesh) -> Mesh:
    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a Mesh, got {type(mesh).__name__}")
    return mesh


def _target(mesh: Mesh, target_vertices) -> int:
    t = check_k(target_vertices, "target_vertices", low=4)
    if t >= mesh.n_vertices:
        raise InputError(f"target_vertices = {t} must be below the {mesh.n_vertices} vertices")
    return t


class Decimation(NamedTuple):
    """A coarse mesh and where each fine vertex went (unpacks as ``coarse, mapping = …``).

    Attributes
    ----------
    mesh : Mesh
        The coarse mesh.
    mapping : (n_fine,) ndarray of int
        The coarse vertex each fine vertex was collapsed into.
    """

    mesh: Mesh
    mapping: np.ndarray


def _compact(vertices, faces, labels) -> Decimation:
    """Drop unreferenced vertices; relabel the fine → coarse map accordingly."""
    used = np.unique(faces)
    new = np.full(len(vertices), -1, np.int64)
    new[used] = np.arange(len(used))
    return Decimation(Mesh(vertices[used], new[faces]), new[labels])


def qem_decimate(mesh: Mesh, target_vertices: int) -> Decimation:
    """Quadric-error decimation (Garland & Heckbert, "Surface simplification using quadric
    error metrics", SIGGRAPH 1997; the ``fast-simplification`` package, extra
    ``specgeo[simplify]``) to about ``target_vertices`` vertices.

    Parameters
    ----------
    mesh : Mesh
    target_vertices : int

    Returns
    -------
    Decimation
        ``(mesh, mapping)``: the coarse mesh and the coarse vertex each fine vertex was
        collapsed into.
    """
    import fast_simplification

    _mesh(mesh)
    t = _target(mesh, target_vertices)
    count = int(round(mesh.n_faces * t / mesh.n_vertices))
    v, f = np.array(mesh.vertices), mesh.faces.astype(np.int32)   # writable copies
    _, _, collapses = fast_simplification.simplify(v, f, target_count=count,
                                                   return_collapses=True)
    pts, faces, mapping = fast_simplification.replay_simplification(v.copy(), f.copy(), collapses)
    return _compact(np.asarray(pts), np.asarray(faces, np.int64), np.asarray(mapping, np.int64))


# ----------------------------------------------------------------- spectral collapses
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (m, 3) arrays (np.cross is slow on small arrays)."""
    return np.column_stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
                            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]])


def _cot_contrib(p: np.ndarray, f: np.ndarray) -> np.ndarray:
    """(m, 3, k) contributions of triangles (corner positions p (m, 3, 3), corner values
    f (m, 3, k)) to ``(L F)`` at their corners: ``½[cot_c (F_a − F_b) + cot_b (F_a − F_c)]``."""
    e = [p[:, (i + 2) % 3] - p[:, (i + 1) % 3] for i in range(3)]   # edge opposite corner i
    area2 = np.sqrt((_cross(e[0], e[1]) ** 2).sum(1))
    cot = np.stack([-np.einsum("ij,ij->i", e[(i + 1) % 3], e[(i + 2) % 3]) for i in range(3)],
                   1) / np.maximum(area2, 1e-300)[:, None]
    out = np.empty_like(f)
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        out[:, a] = 0.5 * (cot[:, c, None] * (f[:, a] - f[:, b])
                           + cot[:, b, None] * (f[:, a] - f[:, c]))
    return out


def _quadrics(mesh: Mesh) -> np.ndarray:
    """(n, 4, 4) sums of the plane quadrics of the incident faces (Garland & Heckbert)."""
    v = mesh.vertices[mesh.faces]
    nrm = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1), 1e-300)[:, None]
    plane = np.column_stack([nrm, -np.einsum("ij,ij->i", nrm, v[:, 0])])
    K = np.einsum("mi,mj->mij", plane, plane)
    Q = np.zeros((mesh.n_vertices, 4, 4))
    for c in range(3):
        np.add.at(Q, mesh.faces[:, c], K)
    return Q


class _Collapser:
    """Edge-collapse state: positions, faces, vertex→faces, quadrics, restricted
    eigenfunctions, cached ``(L F)`` rows and per-vertex errors (module docstring)."""

    def __init__(self, mesh: Mesh, F: np.ndarray, lam: np.ndarray, M: np.ndarray):
        self.V = np.array(mesh.vertices)
        self.faces = np.array(mesh.faces)
        self.face_alive = np.ones(len(self.faces), bool)
        self.vf = [set() for _ in range(mesh.n_vertices)]
        for fi, f in enumerate(self.faces.tolist()):
            for v in f:
                self.vf[v].add(fi)
        self.Q = _quadrics(mesh)
        self.F, self.M = F.copy(), M.copy()
        self.w = 1.0 / lam**2
        self.lam = lam
        self.boundary = np.zeros(mesh.n_vertices, bool)
        self.boundary[mesh.boundary_vertices] = True
        self.contrib = _cot_contrib(self.V[self.faces], self.F[self.faces])
        self.LF = np.zeros_like(F)
        for c in range(3):
            np.add.at(self.LF, self.faces[:, c], self.contrib[:, c])
        self.err = self._errors(self.LF, self.F, self.M)
        self.label = np.arange(mesh.n_vertices)
        self.version = np.zeros(mesh.n_vertices, np.int64)

    def _errors(self, LF, F, M):
        r = LF / M[:, None] - F * self.lam
        return M * ((r * r) @ self.w)

    def neighbours(self, v) -> set:
        return set(self.faces[list(self.vf[v])].ravel().tolist()) - {v}

    def _place(self, i, j) -> np.ndarray:
        Q = self.Q[i] + self.Q[j]
        cands = [self.V[i], self.V[j], 0.5 * (self.V[i] + self.V[j])]
        A = Q[:3, :3]
        if abs(np.linalg.det(A)) > 1e-12 * max(np.abs(A).max(), 1e-300) ** 3:
            cands.append(np.linalg.solve(A, -Q[:3, 3]))
        h = np.column_stack([np.array(cands), np.ones(len(cands))])
        return cands[int(np.argmin(np.einsum("ci,ij,cj->c", h, Q, h)))]

    def evaluate(self, i, j):
        """(cost, position, new face corners, faces removed/changed) of collapsing j into i,
        or None if the collapse is not allowed."""
        if self.boundary[i] or self.boundary[j]:
            return None
        ni, nj = self.neighbours(i), self.neighbours(j)
        around = self.vf[i] | self.vf[j]
        shared = self.vf[i] & self.vf[j]
        if len(shared) != 2 or len(ni & nj) != 2 or len(ni | nj) <= 3:
            return None                                  # link condition, tetrahedron
        p = self._place(i, j)
        kept = np.array(sorted(around - shared))
        corners = self.faces[kept].copy()
        corners[corners == j] = i
        pos = self.V[corners]
        pos[corners == i] = p
        old = self.V[self.faces[kept]]
        n_old = _cross(old[:, 1] - old[:, 0], old[:, 2] - old[:, 0])
        n_new = _cross(pos[:, 1] - pos[:, 0], pos[:, 2] - pos[:, 0])
        dots = (n_old * n_new).sum(1)
        if np.any(dots <= 0.05 * np.sqrt((n_old**2).sum(1) * (n_new**2).sum(1))):
            return None                                  # a face flips or degenerates
        Fi = (self.M[i] * self.F[i] + self.M[j] * self.F[j]) / (self.M[i] + self.M[j])
        fvals = self.F[corners]
        fvals[corners == i] = Fi
        new = _cot_contrib(pos, fvals)
        af = np.array(sorted(around))
        touched = np.unique(self.faces[af])
        touched = touched[touched != j]
        LF = self.LF[touched].copy()
        old_c = self.faces[af].ravel()
        keep = old_c != j                                   # remove the old faces' terms
        np.subtract.at(LF, np.searchsorted(touched, old_c[keep]),
                       self.contrib[af].reshape(-1, LF.shape[1])[keep])
        np.add.at(LF, np.searchsorted(touched, corners.ravel()),   # add the new faces' terms
                  new.reshape(-1, LF.shape[1]))
        F = self.F[touched].copy()
        M = self.M[touched].copy()
        ri = int(np.searchsorted(touched, i))
        F[ri], M[ri] = Fi, self.M[i] + self.M[j]
        after = self._errors(LF, F, M).sum()
        before = self.err[touched].sum() + self.err[j]
        return after - before, p, kept, corners, new, touched, LF, F, M

    def collapse(self, i, j, result):
        _, p, kept, corners, new, touched, LF, F, M = result
        for fi in self.vf[i] & self.vf[j]:
            self.face_alive[fi] = False
            for u in self.faces[fi]:
                self.vf[u].discard(fi)
        for fi in self.vf[j]:
            self.vf[i].add(fi)
        self.vf[j] = set()
        self.faces[kept] = corners
        self.contrib[kept] = new
        self.V[i] = p
        self.Q[i] += self.Q[j]
        self.LF[touched], self.F[touched], self.M[touched] = LF, F, M
        self.err[touched] = self._errors(LF, F, M)
        self.err[j] = self.M[j] = 0.0
        self.label[self.label == j] = i
        self.version[touched] += 1
        self.version[j] = -1


def spectral_decimate(mesh: Mesh, target_vertices, k: int = 20):
    """Decimate by spectrum-driven edge collapses (module docstring), keeping the first ``k``
    non-zero eigenpairs of the cotangent (lumped mass) operator.  Pure Python edge
    collapses: a few thousand collapses a minute.

    Parameters
    ----------
    mesh : Mesh
    target_vertices : int or sequence of int
        One collapse sequence serves every target.
    k : int

    Returns
    -------
    Decimation or list of Decimation
        ``(mesh, mapping)``: the coarse mesh and the fine → coarse vertex map; a list, in
        the order given, for a sequence of targets.
    """
    _mesh(mesh)
    many = not np.isscalar(target_vertices)
    targets = [_target(mesh, t) for t in np.atleast_1d(target_vertices)]
    k = check_k(k)
    op = cotan_laplacian(mesh, mass="lumped")
    basis = eigenbasis(op, k + 1)
    nz = int(basis.info.get("n_zero", 1))
    F, lam = basis.eigenvectors[:, nz:], basis.eigenvalues[nz:]
    state = _Collapser(mesh, F, lam, op.mass.diagonal())
    heap = []

    def push(a, b):
        r = state.evaluate(a, b)
        if r is not None:
            heapq.heappush(heap, (r[0], a, b, state.version[a], state.version[b]))

    for a, b in mesh.edges.tolist():   # the cost does not depend on the direction
        push(a, b)
    alive, out = mesh.n_vertices, {}
    for t in sorted(set(targets), reverse=True):
        while alive > t and heap:
            _, a, b, va, vb = heapq.heappop(heap)
            if state.version[a] < 0 or state.version[b] < 0:
                continue
            if (va, vb) != (state.version[a], state.version[b]):
                if b in state.neighbours(a):
                    push(a, b)                            # stale cost: re-evaluate
                continue
            r = state.evaluate(a, b)
            if r is None:
                continue
            state.collapse(a, b, r)
            alive -= 1
            for u in state.neighbours(a):
                push(a, u)
        out[t] = _compact(state.V, state.faces[state.face_alive], state.label)
    return [out[t] for t in targets] if many else out[targets[0]]


# ------------------------------------------------------------------------ measurement
@deprecated_signature(keyword_only=("mass",))
def spectrum_change(fine: Mesh, coarse: Mesh, mapping, k: int = 20,
                    *, mass: str = "fem") -> dict:
    """How the first ``k`` non-zero eigenpairs move from ``fine`` to ``coarse``.

    Parameters
    ----------
    fine, coarse : Mesh
    mapping : (n_fine,) array_like of int
        The coarse vertex of each fine vertex.
    k : int
    mass : str
        The mass kind of both operators.

    Returns
    -------
    dict
        ``{"fine": λ (k,), "coarse": λ (k,), "relative_error": |λ_c − λ_f|/λ_f (k,),
        "angles": principal angles (k,) in radians, ascending}`` — the angles between
        span(φ_2..φ_{k+1}) on the fine mesh and the coarse eigenfunctions prolonged by
        ``mapping``, in the fine lumped-mass inner product.

    Raises
    ------
    InputError
        If ``mapping`` does not fit the meshes.
    """
    _mesh(fine), _mesh(coarse)
    k = check_k(k)
    m = np.asarray(mapping)
    if m.shape != (fine.n_vertices,) or m.min() < 0 or m.max() >= coarse.n_vertices:
        raise InputError("mapping must give a coarse vertex for every fine vertex")
    bf = eigenbasis(cotan_laplacian(fine, mass=mass), k + 1)
    bc = eigenbasis(cotan_laplacian(coarse, mass=mass), k + 1)
    lf, lc = bf.eigenvalues[1:], bc.eigenvalues[1:]
    w = np.sqrt(cotan_laplacian(fine, mass="lumped").mass.diagonal())[:, None]
    angles = sla.subspace_angles(w * bf.eigenvectors[:, 1:], w * bc.eigenvectors[m, 1:])
    return {"fine": lf, "coarse": lc, "relative_error": np.abs(lc - lf) / lf,
            "angles": np.sort(angles)}


__all__ = ["qem_decimate", "spectral_decimate", "spectrum_change"]
