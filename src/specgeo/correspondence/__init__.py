"""Shape correspondence: point maps and functional maps (:mod:`.maps` states the direction
convention), functional maps from descriptors (:mod:`.fmap`) with the orientation term
(:mod:`.orientation`), ICP, ZoomOut and bijective ZoomOut (:mod:`.refine`, on samples from
:mod:`.sampling`), unit-area normalization (:mod:`.scale`), the one-call pipeline
:func:`match` (:mod:`.pipeline`), intrinsic self-symmetry (:mod:`.symmetry`), heat-kernel
registration and tensor matching (:mod:`.registration`), the standard evaluation
(:mod:`.evaluation`) and the eigenfunction-count study of [Study] (:mod:`.study`)."""

from . import evaluation
from .fmap import FunctionalMapEnergy, fit_functional_map
from .maps import FunctionalMap, PointMap
from .partial import PartialMatch, match_partial
from .pipeline import METHODS, Match, match
from .refine import Refinement, icp, zoomout
from .registration import match_features, register
from .scale import unit_area
from .study import run_study
from .symmetry import reflection_symmetry

__all__ = ["PointMap", "FunctionalMap", "fit_functional_map", "FunctionalMapEnergy", "icp",
           "zoomout", "Refinement", "match", "Match", "METHODS", "evaluation", "register", "match_features",
           "run_study", "unit_area", "reflection_symmetry", "PartialMatch", "match_partial"]
