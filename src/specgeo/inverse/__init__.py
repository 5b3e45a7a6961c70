"""Inverse spectral geometry (references §10; [Tutorial], "can one hear the shape of a drum?").

NumPy only:

* :mod:`.hearing` — area, boundary length and Euler characteristic from eigenvalues
  (heat-trace asymptotics, Weyl's law);
* :mod:`.localized_harmonics` — a basis localized on a region, orthogonal to a global one
  (Melzi et al. 2018);
* :mod:`.metric` — the metric (edge lengths) from eigenvalues and eigenfunctions;
* :mod:`.embedding` — the coordinates: that metric embedded nearest a template;
* :mod:`.unions` — the spectrum of a union of parts by Dirichlet–Neumann bracketing, and
  the parts localized on a template and joined (after Moschella et al. 2022; its
  Hamiltonian route needs PyTorch, imported on call).

With PyTorch (the optional extra ``specgeo[torch]``), imported on first use:

* :mod:`.spectra` — eigenvalues as differentiable functions of vertex positions and of a
  potential (:class:`SpectralProblem`);
* :mod:`.isospectral` — isospectralization, "hear the drum" (Cosmo et al. 2019);
* :mod:`.localization` — partial-shape localization by Hamiltonian spectrum alignment
  (Rampini et al. 2019);
* :mod:`.adversarial` — universal spectral adversarial attacks on a shape classifier and
  on ShapeDNA retrieval (Rampini et al. 2021).

The isospectral Gordon–Webb–Wolpert drums are in :mod:`specgeo.datasets.drums`.
"""

from importlib import import_module

from .hearing import (HeardInvariants, corner_constant, eigenvalues_needed, hear, heat_trace,
                      heat_trace_invariants, weyl_invariants)
from ..correspondence.evaluation import region_iou
from ..errors import MissingDependencyError
from ..mesh import partial_shape
from .localized_harmonics import localized_harmonics
from .metric import MetricResult, metric_from_eigenpairs, metric_from_operator
from .embedding import EmbeddingResult, embedding_from_eigenpairs, embedding_from_metric
from .unions import (JoinedParts, UnionSpectrum, cut_parts, fit_scale, geodesic_cells,
                     join_parts, union_spectrum)

_TORCH = {
    "SpectralProblem": "spectra", "cluster_mean": "spectra",
    "isospectralize": "isospectral", "IsospectralResult": "isospectral",
    "IsospectralOptions": "isospectral",
    "aligned_hausdorff": "isospectral", "planar_deformation_basis": "isospectral",
    "surface_deformation_basis": "isospectral",
    "localize": "localization", "LocalizationResult": "localization",
    **{name: "adversarial" for name in (
        "perturbation_basis", "perturb", "relative_displacement", "random_coefficients",
        "ShapeClassifier", "train_classifier", "ShapeDNARetrieval", "UniversalAttack",
        "universal_attack", "attack_success", "random_success", "AttackCurve",
        "success_curve")},
}

__all__ = ["HeardInvariants", "hear", "heat_trace", "heat_trace_invariants", "weyl_invariants",
           "corner_constant", "eigenvalues_needed", "localized_harmonics", "MetricResult",
           "metric_from_eigenpairs", "metric_from_operator", "EmbeddingResult",
           "embedding_from_eigenpairs", "embedding_from_metric", "partial_shape", "region_iou",
           "UnionSpectrum", "JoinedParts", "union_spectrum", "join_parts", "cut_parts",
           "geodesic_cells", "fit_scale",
           *_TORCH]


def __getattr__(name):
    if name not in _TORCH:
        raise AttributeError(f"module 'specgeo.inverse' has no attribute {name!r}")
    try:
        module = import_module(f".{_TORCH[name]}", __name__)
    except ImportError as exc:
        if exc.name != "torch":
            raise
        raise MissingDependencyError(f"specgeo.inverse.{name} needs PyTorch: pip install "
                                     "'specgeo[torch]' (torch==2.13.0)") from exc
    return getattr(module, name)
