"""Discrete Laplace–Beltrami operators (references §1); see :class:`Operator` for the
sign convention."""

from .base import Operator
from .cotangent import MASS_KINDS, cotan_laplacian, cotan_stiffness, mass_matrix
from .graph import graph_laplacian
from .hamiltonian import hamiltonian, potential_mass
from .anisotropic import anisotropic_laplacian, anisotropic_stiffness, principal_curvatures
from .pointcloud import pointcloud_laplacian, robust_mesh_laplacian
from .scale_invariant import angle_defects, gaussian_curvature, scale_invariant_laplacian
from .tetrahedral import tet_laplacian, tet_mass, tet_stiffness

__all__ = ["Operator", "MASS_KINDS", "cotan_laplacian", "cotan_stiffness", "mass_matrix",
           "graph_laplacian", "hamiltonian", "potential_mass",
           "anisotropic_laplacian", "anisotropic_stiffness", "principal_curvatures",
           "pointcloud_laplacian", "robust_mesh_laplacian",
           "angle_defects", "gaussian_curvature", "scale_invariant_laplacian",
           "tet_laplacian", "tet_mass", "tet_stiffness"]
from .poisson import PoissonSolver, boundary_load, solve_poisson  # noqa: E402
from .free import FreeOperator, free_operator  # noqa: E402

__all__ += ["PoissonSolver", "boundary_load", "solve_poisson", "FreeOperator", "free_operator"]
