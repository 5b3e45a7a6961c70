"""Graph (combinatorial) Laplacian ``D − A`` of the edge graph, and its normalized forms.

Correct only for uniform sampling -- a baseline, and the basis Karni & Gotsman (2000) use
for compression because it depends on the connectivity alone.

* ``normalization=None``  : ``L = D − A``, ``B = I``;
* ``"symmetric"``          : ``L = I − D^{-1/2} A D^{-1/2}``, ``B = I``;
* ``"random_walk"``        : ``L = D − A``, ``B = D`` (i.e. ``D⁻¹L``, eigenvalues in [0, 2]).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import OperatorError
from ..mesh.core import Mesh
from .base import Operator


def graph_laplacian(mesh: Mesh, normalization: str | None = None) -> Operator:
    """Combinatorial Laplacian of the mesh edge graph (see module docstring).

    Parameters
    ----------
    mesh : Mesh
        A mesh (only its edges are used).
    normalization : {None, "symmetric", "random_walk"}, optional
        ``L = D − A`` with ``B = I``; ``L = I − D^{-1/2} A D^{-1/2}`` with ``B = I``; or
        ``L = D − A`` with ``B = D``.

    Returns
    -------
    Operator
        The graph operator; isolated vertices are constrained.

    Raises
    ------
    OperatorError
        An unknown ``normalization``.
    """
    adj = mesh.adjacency.astype(np.float64)
    deg = np.asarray(adj.sum(axis=1)).ravel()
    isolated = deg == 0
    lap = (sp.diags(deg) - adj).tocsr()
    if normalization is None:
        mass, kind = sp.identity(mesh.n_vertices, format="csr"), "identity"
    elif normalization == "symmetric":
        s = np.where(isolated, 0.0, 1.0 / np.sqrt(np.where(isolated, 1.0, deg)))
        lap = (sp.diags((~isolated).astype(float)) - sp.diags(s) @ adj @ sp.diags(s)).tocsr()
        mass, kind = sp.identity(mesh.n_vertices, format="csr"), "identity"
    elif normalization == "random_walk":
        mass, kind = sp.diags(deg).tocsr(), "degree"
    else:
        raise OperatorError("normalization must be None, 'symmetric' or 'random_walk', "
                            f"got {normalization!r}")
    return Operator(lap, mass, "graph", kind, "neumann", isolated,
                    {"normalization": normalization})
