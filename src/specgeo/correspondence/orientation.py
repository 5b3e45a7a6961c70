"""Orientation operators of descriptors (Ren, Poulenard, Wonka & Ovsjanikov 2018,
"Continuous and orientation-preserving correspondences via functional maps", ACM TOG 37(6),
SIGGRAPH Asia).

For a function f on an oriented surface with unit normal n, the operator

    O_f(g) = ⟨n, ∇f × ∇g⟩ = ⟨n × ∇f, ∇g⟩

measures the signed angle between the two gradients.  An orientation-preserving isometry T
satisfies ``O_{f∘T}(g∘T) = O_f(g)∘T``, a reflection flips its sign.  So among the maps that
preserve descriptors, a functional map C of an orientation-preserving map commutes with the
reduced operators, ``C O^X_f ≈ O^Y_{f'} C``, while a left–right flip gives
``C O^X_f ≈ −O^Y_{f'} C`` — the term that tells a shape from its mirror image, which
descriptors and the Laplacian cannot (they are intrinsic, hence blind to reflections).

Discretization (piecewise-linear f, g; per face t with vertices i and opposite edges e_i,
oriented counter-clockwise about n): ``∇g_t = Σ_i g_i (n × e_i) / (2 a_t)``, so
``(O_f g)_t = Σ_i g_i ⟨∇f_t, e_i⟩ / (2 a_t)`` (``(n×u)·(n×v) = u·v`` for tangent u, v).
Its weak form against a piecewise-linear h, ``∫ h O_f(g) = Σ_t (h̄_t a_t)(O_f g)_t`` with
``h̄_t`` the mean of h over the face, gives the reduced (k, k) operator

    Ô_f = Φᵀ B O_f Φ = (1/6) Σ_t (Σ_{j∈t} Φ_j)ᵀ (Σ_{i∈t} ⟨∇f_t, e_i⟩ Φ_i),

free of face areas, hence of the units when Φ is the unit-area basis.  f is linear on each
face, so ``⟨∇f_t, e_i⟩`` is the difference of f along the edge e_i (for e_0 = v_2 − v_1:
``f_2 − f_1``), computed as such.  It is the operator of
pyFM's ``get_orientation_op`` (with the same lumped face-to-vertex weights), compared in
``tests/correspondence/test_orientation.py``.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..mesh.core import Mesh


def face_gradients(mesh: Mesh, functions) -> np.ndarray:
    """Per-face gradients (m, 3, q) of the piecewise-linear interpolants of (n, q) vertex
    functions: ``∇f_t = Σ_i f_i (n_t × e_i) / (2 a_t)``.  Degenerate faces get 0."""
    f = np.asarray(functions, dtype=np.float64)
    f = f[:, None] if f.ndim == 1 else f
    v, F = mesh.vertices, mesh.faces
    edges = _opposite_edges(mesh)                                     # (m, 3 corners, 3)
    cross = np.cross(v[F[:, 1]] - v[F[:, 0]], v[F[:, 2]] - v[F[:, 0]])  # n_t · 2 a_t
    twice_area_sq = np.einsum("md,md->m", cross, cross)
    rot = np.cross(cross[:, None, :], edges)                          # 2a_t (n × e_i)
    rot /= np.where(twice_area_sq > 0, twice_area_sq, np.inf)[:, None, None]
    return np.einsum("mid,miq->mdq", rot, f[F])


def _opposite_edges(mesh: Mesh) -> np.ndarray:
    """(m, 3, 3): for corner i of each face, the edge vector opposite to it,
    counter-clockwise (e_0 = v_2 − v_1, e_1 = v_0 − v_2, e_2 = v_1 − v_0)."""
    v, F = mesh.vertices, mesh.faces
    return np.stack([v[F[:, 2]] - v[F[:, 1]], v[F[:, 0]] - v[F[:, 2]],
                     v[F[:, 1]] - v[F[:, 0]]], axis=1)


def orientation_operators(mesh: Mesh, eigenvectors, descriptors) -> np.ndarray:
    """The reduced orientation operators ``Ô_f`` (q, k, k) of each descriptor column f in the
    basis ``eigenvectors`` (n, k), B-orthonormal (module docstring).

    Raises
    ------
    ValueError
        If the mesh is not a triangle mesh with one row of ``eigenvectors`` and
        ``descriptors`` per vertex.
    """
    phi = np.asarray(eigenvectors, dtype=np.float64)
    d = np.asarray(descriptors, dtype=np.float64)
    d = d[:, None] if d.ndim == 1 else d
    if mesh.faces.ndim != 2 or mesh.faces.shape[1] != 3:
        raise InputError("orientation operators need a triangle mesh")
    if not phi.shape[0] == d.shape[0] == mesh.n_vertices:
        raise InputError(f"{phi.shape[0]} eigenvector rows and {d.shape[0]} descriptor rows "
                         f"for a mesh of {mesh.n_vertices} vertices")
    F = mesh.faces
    v = mesh.vertices
    cross = np.cross(v[F[:, 1]] - v[F[:, 0]], v[F[:, 2]] - v[F[:, 0]])
    live = (np.einsum("md,md->m", cross, cross) > 0)[:, None]        # degenerate faces: 0
    # ⟨∇f_t, e_i⟩ is the difference of f along the edge e_i (f is linear on the face)
    values = d[F]                                                     # (m, 3 corners, q)
    dots = np.stack([values[:, (i + 2) % 3] - values[:, (i + 1) % 3] for i in range(3)],
                    axis=2) * live[:, :, None]                        # (m, q, 3 edges)
    corners = phi[F]                                                  # (m, 3, k)
    summed = corners.sum(axis=1) / 6.0                                # (m, k)
    # Ô_f[a, l] = Σ_t summed[t, a] Σ_i ⟨∇f_t, e_i⟩ Φ_l(v_i): per face (q, 3) × (3, k), then
    # one (k, m) × (m, q k) product
    weighted = np.matmul(dots, corners)                               # (m, q, k)
    k, q = phi.shape[1], d.shape[1]
    out = summed.T @ weighted.reshape(len(F), q * k)                  # (k, q k)
    return np.ascontiguousarray(out.reshape(k, q, k).transpose(1, 0, 2))

def _landmark_sines(mesh: Mesh, vertices, distances) -> np.ndarray:
    """(L, L, L): at landmark a, the sine of the signed angle from the gradient of the
    distance field of landmark b to that of landmark c about the surface normal,
    ``⟨n_a, ĝ_ab × ĝ_ac⟩`` (gradients and normal averaged over the faces around a, weighted
    by their areas)."""
    from scipy.sparse import csr_matrix

    F, v = mesh.faces, mesh.vertices
    cross = np.cross(v[F[:, 1]] - v[F[:, 0]], v[F[:, 2]] - v[F[:, 0]])   # n_t · 2 a_t
    weight = np.linalg.norm(cross, axis=1)
    incidence = csr_matrix((np.tile(weight, 3), (F.T.ravel(), np.tile(np.arange(len(F)), 3))),
                           shape=(mesh.n_vertices, len(F)))[np.asarray(vertices)]   # (L, m)
    grads = face_gradients(mesh, np.asarray(distances, dtype=np.float64).T)         # (m, 3, L)
    g = np.einsum("lm,mdq->lqd", incidence.toarray(), grads)                         # (L, L, 3)
    g /= np.maximum(np.linalg.norm(g, axis=2, keepdims=True), 1e-300)
    normal = incidence @ cross
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    return np.einsum("ad,abcd->abc", normal, np.cross(g[:, :, None, :], g[:, None, :, :]))


def landmark_orientation(part: Mesh, full: Mesh, landmarks, *, min_sine: float = 0.2) -> float:
    """Whether sparse matches preserve orientation: the mean agreement of the turning sense of
    landmark triplets on the two shapes.

    At landmark a the gradients of the geodesic distance fields of two other landmarks b, c
    span the tangent plane, and the sign of ``⟨n_a, ∇d_b × ∇d_c⟩`` (n_a the normal) says
    whether b is reached turning counter-clockwise from c.  An orientation-preserving
    isometry keeps that sign, a reflection (a left–right flip) reverses it — the triple
    product that Ren, Poulenard, Wonka & Ovsjanikov ("Continuous and orientation-preserving
    correspondences via functional maps", ACM TOG 37(6), 2018) integrate in their
    orientation term, evaluated here on landmark triplets:

        o = mean over triplets (a; b, c) of sign(s_M(a; b, c) · s_N(T a; T b, T c)),

    the triplets whose sines exceed ``min_sine`` on both shapes (nearly parallel gradients
    have no reliable sign).  o = 1 for an orientation-preserving set, −1 for a mirrored one;
    a set mixing the two sides lies between.  Measured on SHREC'16 / FAUST landmark sets: the
    wholly mirrored sets (SHREC ``cuts_centaur_2``, ``holes_centaur_1``) −0.64 and −0.40, the
    direct ones up to +0.64; noisy for sets of four or five landmarks.

    Both meshes must be oriented consistently (e.g. a part cut from the full shape, or both
    with outward normals): reversing one mesh's faces negates o.

    Parameters
    ----------
    part, full : Mesh
        the two shapes.
    landmarks : Landmarks
        matches ``landmarks.part`` ↦ ``landmarks.full`` with their distance fields
        (``part_distances``, ``full_distances``: (L, n) arrays).
    min_sine : float
        triplets with a smaller |sine| on either shape are left out.

    Returns
    -------
    float in [−1, 1] (0 when no triplet qualifies).

    Raises
    ------
    InputError
        if the distance fields do not have one row per landmark and one column per vertex.
    """
    L = len(landmarks.part)
    if (landmarks.part_distances.shape != (L, part.n_vertices)
            or landmarks.full_distances.shape != (L, full.n_vertices)
            or len(landmarks.full) != L):
        raise InputError("landmark distance fields need one row per landmark and one column "
                         "per vertex of each shape")
    s_part = _landmark_sines(part, landmarks.part, landmarks.part_distances)
    s_full = _landmark_sines(full, landmarks.full, landmarks.full_distances)
    a, b, c = np.meshgrid(np.arange(L), np.arange(L), np.arange(L), indexing="ij")
    valid = ((a != b) & (a != c) & (b != c)
             & (np.abs(s_part) > min_sine) & (np.abs(s_full) > min_sine))
    if not valid.any():
        return 0.0
    return float(np.mean(np.sign(s_part[valid] * s_full[valid])))
