"""Heat-kernel registration and heat-kernel tensor feature matching ([Zhong] §5.1–5.2,
Zhong's thesis; references §8).

Direction convention as in :mod:`specgeo.correspondence.maps`: every map here goes
**source → target** (``indices[x] = T(x)``); feature pairs are ``(source vertex, target
vertex)`` rows.

The two algorithms live in :mod:`.heat_registration` (registration, §5.2) and
:mod:`.tensor_matching` (tensor matching, §5.1), the edge-graph sampling of the hierarchy in
:mod:`.geodesic_sampling` and their evaluation in :mod:`.registration_evaluation`; this
module gathers their public names.
"""

from ..descriptors.hks import LN10_4  # noqa: F401  (importable from here before the split)
from .geodesic_sampling import edge_graph, farthest_points
from .heat_registration import (Registration, default_time, heat_kernel_coordinates_distance,
                                register)
from .registration_evaluation import feature_error, geodesic_distortion
from .tensor_matching import (FeatureMatch, TensorProblem, build_tensor, heat_kernel_distance,
                              hks_features, local_extrema, match_features, power_iteration)

__all__ = ["register", "Registration", "match_features", "FeatureMatch", "build_tensor",
           "TensorProblem", "power_iteration", "heat_kernel_distance", "hks_features",
           "local_extrema", "farthest_points", "edge_graph", "default_time",
           "heat_kernel_coordinates_distance", "geodesic_distortion", "feature_error"]
