"""Hamiltonian (Schrödinger) operator ``H = L̃ + a·V`` with a potential ``v ≥ 0``.

Discretely ``(L + a·B_v) ψ = λ B ψ`` where ``B_v`` is the potential-weighted mass: with a
diagonal (lumped, Voronoi) mass ``B_v = B·diag(v)``; with a consistent mass the symmetric FEM matrix
``(B_v)_ij = ∫ v φ_i φ_j`` for ``v`` interpolated linearly (per triangle:
``A(v_i/10 + (v_j+v_k)/30)`` on the diagonal, ``A(v_i/30 + v_j/30 + v_k/60)`` off it), which
reduces to ``B`` for ``v = 1``.  Eigenfunctions localize where ``v`` is small
(Choukroun et al. 2018; Rampini et al. 2019; references §1, §10).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import OperatorError
from ..mesh.core import Mesh
from .base import Operator
from .cotangent import cotan_laplacian, mass_matrix


def potential_mass(mesh: Mesh, v) -> sp.csr_matrix:
    """Consistent linear-FEM potential mass ``∫ v φ_i φ_j``.

    Per triangle of area A: ``A(v_i/10 + (v_j + v_k)/30)`` on the diagonal and
    ``A((v_i + v_j)/30 + v_k/60)`` off it, exact for ``v`` linear on the triangle; the
    consistent mass for ``v = 1``.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh.
    v : array_like, shape (n,)
        The potential at the vertices.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n, n)
        The symmetric matrix ``B_v``.
    """
    v = np.asarray(v, dtype=np.float64)
    f, area, n = mesh.faces, mesh.face_areas, mesh.n_vertices
    vf = v[f]  # (m, 3)
    total = vf.sum(axis=1)
    rows, cols, vals = [], [], []
    for a in range(3):
        for b in range(3):
            if a == b:
                w = area * (vf[:, a] / 10 + (total - vf[:, a]) / 30)
            else:
                w = area * ((vf[:, a] + vf[:, b]) / 30 + (total - vf[:, a] - vf[:, b]) / 60)
            rows.append(f[:, a])
            cols.append(f[:, b])
            vals.append(w)
    return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(n, n)).tocsr()


def hamiltonian(mesh: Mesh, potential, strength: float = 1.0, mass: str = "fem",
                boundary: str = "neumann") -> Operator:
    """Hamiltonian operator ``L + a·B_v`` (see module docstring; Y. Choukroun, A. Shtern,
    A. Bronstein, R. Kimmel, *Hamiltonian operator for spectral shape analysis*, IEEE TVCG
    2018).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh.
    potential : array_like, shape (n,)
        The potential v ≥ 0 at the vertices (finite).
    strength : float, default 1.0
        The factor a.
    mass : {"fem", "lumped", "voronoi", "average"}, default "fem"
        The mass kind; ``B_v`` is weighted the same way.
    boundary : {"neumann", "dirichlet"}, default "neumann"
        The boundary condition.

    Returns
    -------
    Operator
        Stiffness ``L + a·B_v``, the mass B, ``kind="hamiltonian"``.

    Raises
    ------
    OperatorError
        A potential of the wrong shape, non-finite or negative, or a bad cotangent operator
        (:func:`~specgeo.operators.cotan_laplacian`).
    """
    v = np.asarray(potential, dtype=np.float64)
    if v.shape != (mesh.n_vertices,) or not np.isfinite(v).all():
        raise OperatorError(f"potential must be a finite array of shape ({mesh.n_vertices},)")
    if (v < 0).any():
        raise OperatorError(f"potential must be ≥ 0, vertex {int(np.argmin(v))} has {v.min()}")
    base = cotan_laplacian(mesh, mass=mass, boundary=boundary)
    if base.mass_is_diagonal:
        bv = sp.diags(base.mass.diagonal() * v)
    elif mass == "fem":
        bv = potential_mass(mesh, v)
    else:  # "average": the same average of consistent and lumped as the mass
        bv = 0.5 * (potential_mass(mesh, v) + sp.diags(mass_matrix(mesh, "lumped").diagonal() * v))
    return Operator(base.stiffness + strength * bv, base.mass, "hamiltonian", mass, boundary,
                    base.constrained, {"strength": float(strength)})
