"""A shape's intrinsic left–right symmetry from an orientation-reversing functional map
(Ren, Poulenard, Wonka & Ovsjanikov 2018, "Continuous and orientation-preserving
correspondences via functional maps", ACM TOG 37(6), §6 "self-symmetry").

A reflection symmetry S of a surface preserves every intrinsic descriptor and commutes with
the Laplacian — so does the identity — but it reverses orientation.  The functional map
Y → Y minimizing the usual energy plus the orientation-*reversing* term
``Σ_j ‖C O_j + O_j C‖²`` (:mod:`~specgeo.correspondence.orientation`) therefore excludes the
identity and finds S; ZoomOut refines it to a dense map.  Used by ``specgeo match --gt`` to
report the error up to the symmetry of the target.  (The GPS sign-flip search for any
intrinsic symmetry is :func:`specgeo.processing.intrinsic_symmetry`.)
"""

from __future__ import annotations

from ..spectrum.basis import Basis
from .fmap import FunctionalMapEnergy
from .maps import FunctionalMap, PointMap
from .refine import zoomout
from .scale import unit_area


def reflection_symmetry(mesh, basis: Basis, k: int | None = None, *, k_init: int = 10,
                       n_descriptors: int = 100, orientation_weight: float = 1.0,
                       n_samples: int | None = 1000) -> PointMap:
    """The self-map Y → Y of the orientation-reversing intrinsic symmetry (module docstring).

    Parameters
    ----------
    mesh : Mesh
        The surface, consistently oriented.
    basis : Basis
        Its eigenbasis (at least ``k`` eigenpairs).
    k, k_init : int
        Final and initial sizes of the map (default k: the basis size, at most 100).  On
        FAUST (tr_reg_000, 010, 024, 036, 049) k_init = 10 finds the symmetry on all five
        (mean error 0.021–0.026 of √area against the mirrored template), k_init = 20
        fails on tr_reg_024 (0.45), as does the GPS sign search of
        :mod:`specgeo.processing.symmetry` (0.55).
    n_descriptors : int
        WKS energies of the fit.
    orientation_weight : float
        Weight of the orientation-reversing term (the only term that rules out the
        identity, hence larger than in matching).
    n_samples : int or None
        Farthest-point samples of the ZoomOut fit.

    Returns
    -------
    PointMap
        ``S`` with ``S.indices[y]`` the mirror vertex of y.  A shape without a reflection
        symmetry still gets the orientation-reversing map of least energy: check it (e.g.
        its geodesic distortion) before trusting it.
    """
    from .pipeline import descriptor_features
    from .sampling import farthest_point_samples

    k = min(basis.k, 100) if k is None else k
    b = unit_area(basis)
    d, _, _ = descriptor_features(b, b, "wks", k, n_descriptors)
    energy = FunctionalMapEnergy(b, b, d, d, k_init, commutativity_weight=1.0,
                                 orientation_weight=orientation_weight, source_mesh=mesh,
                                 target_mesh=mesh, orientation="reversing")
    s = None if n_samples is None else farthest_point_samples(mesh.vertices, n_samples)
    _, S = zoomout(FunctionalMap(energy.solve()), b, b, k=k,
                   samples=None if s is None else (s, s))
    return S
