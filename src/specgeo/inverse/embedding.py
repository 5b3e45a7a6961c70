"""Shape from eigenvalues and eigenfunctions: the coordinates (an embedding of the metric).

The cotangent/FEM eigenpairs are intrinsic: they determine the edge lengths
(:mod:`specgeo.inverse.metric`, exact from a few eigenpairs) and nothing else, so the
coordinates can only be recovered up to an isometry.  For a triangulated surface the edge
lengths are generically rigid — a closed genus-0 mesh has ``E = 3n − 6`` edges, exactly the
degrees of freedom of its vertices modulo rigid motion (Gluck, "Almost all simply connected
closed surfaces are rigid", Geometric Topology, LNM 438, 1975) — but not globally: mirrored
"caps" and near-isometric bends are other embeddings of nearly the same lengths, so the
recovered shape is the embedding *nearest a template* ``X₀``.  Two steps:

1. the lengths ``ℓ`` from the eigenpairs (:func:`specgeo.inverse.metric_from_eigenpairs`,
   started from the template's lengths);
2. a distance-geometry fit of the vertices (:func:`embedding_from_metric`): Gauss–Newton
   (``scipy.optimize.least_squares``, analytic sparse Jacobian) on the relative stress::

       min_X  Σ_e ((‖x_i − x_j‖² − ℓ_e²)/ℓ_e²)²  +  δ² Σ_i ‖x_i − x⁰_i‖²/ℓ̄²

   from ``X₀``; the small damping δ picks the rigid motion (and any flex the lengths leave
   free) closest to the template.

Everything hinges on the template being in the basin of the true embedding (measured in
docs/inverse.md: exact to 1e-10 on a bumpy sphere from the unit sphere; 19× closer but not
exact from a straight to a bent tube, whose exact lengths admit a near-flex; no progress on
a FAUST body from another subject's pose).

This is the "shape from Laplacian" inverse problem of the EG 2022 tutorial "Inverse
computational spectral geometry" (Rodolà, Cosmo, Ovsjanikov, Rampini, Melzi, Marin), posed
with the eigenfunctions known, in contrast to isospectralization from eigenvalues alone
(Cosmo, Panine, Rampini, Ovsjanikov, Bronstein & Rodolà, "Isospectralization, or how to hear
shape, style, and correspondence", CVPR 2019; :func:`specgeo.inverse.isospectralize`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import least_squares

from ..errors import ConvergenceError, InputError, SpecgeoWarning
from ..mesh.core import Mesh
from .metric import MetricResult, edge_lengths, metric_from_eigenpairs

#: a fit whose largest relative edge-length misfit exceeds this is reported with a warning
LENGTH_TOLERANCE = 1e-3
#: inner least-squares tolerances of each Gauss–Newton step (the default, inexact steps need
#: ~20× more iterations on the nearly singular rigid directions)
LSMR = {"atol": 1e-12, "btol": 1e-12}


@dataclass
class EmbeddingResult:
    """Vertex positions recovered from a metric (and the metric, from eigenpairs).

    Attributes
    ----------
    mesh : the recovered mesh (the template's connectivity, the fitted vertices).
    lengths : (E,) the edge lengths that were embedded.
    length_error : max_e |‖x_i − x_j‖ − ℓ_e| / ℓ_e of the fit.
    iterations : Gauss–Newton Jacobian evaluations of the embedding step.
    metric : the :class:`~specgeo.inverse.metric.MetricResult` when fitted from eigenpairs.
    """

    mesh: Mesh
    lengths: np.ndarray
    length_error: float
    iterations: int
    metric: MetricResult | None = None


class _Stress:
    """Relative stress residuals and their sparse Jacobian in the flattened (n·3) vertices."""

    def __init__(self, edges: np.ndarray, lengths: np.ndarray, x0: np.ndarray, damping: float):
        self.edges, self.target = edges, lengths**2
        self.x0, self.n = x0, len(x0) // 3
        self.damping = damping / float(np.mean(lengths))
        ne = len(edges)
        self.rows = np.repeat(np.arange(ne), 6)
        cols = 3 * edges[:, [0, 0, 0, 1, 1, 1]] + np.array([0, 1, 2, 0, 1, 2])
        self.cols = cols.ravel()

    def _differences(self, x):
        X = x.reshape(-1, 3)
        return X[self.edges[:, 0]] - X[self.edges[:, 1]]

    def __call__(self, x):
        d = self._differences(x)
        stress = (np.einsum("ed,ed->e", d, d) - self.target) / self.target
        return np.concatenate([stress, self.damping * (x - self.x0)])

    def jacobian(self, x):
        g = 2.0 * self._differences(x) / self.target[:, None]
        vals = np.hstack([g, -g]).ravel()
        J = sp.csr_matrix((vals, (self.rows, self.cols)), shape=(len(self.edges), 3 * self.n))
        return sp.vstack([J, self.damping * sp.identity(3 * self.n, format="csr")]).tocsr()


def embedding_from_metric(mesh: Mesh, lengths, *, initial=None, damping: float = 1e-6,
                          max_nfev: int = 200) -> EmbeddingResult:
    """Vertex positions whose edge lengths are ``lengths``, nearest the template (module
    docstring, step 2).

    Parameters
    ----------
    mesh : the connectivity; its vertices are the template ``X₀`` unless ``initial`` is given.
    lengths : (E,) target lengths of ``mesh.edges``.
    initial : (n, 3) template positions (default ``mesh.vertices``).
    damping : δ, the weight of ``‖X − X₀‖/ℓ̄`` (fixes the rigid motion; small, so the
        lengths decide everything they determine).
    max_nfev : Gauss–Newton budget.

    Returns
    -------
    :class:`EmbeddingResult` (``metric`` is None).  When the lengths cannot be embedded
    near the template (``length_error`` > ``LENGTH_TOLERANCE``) a
    :class:`~specgeo.errors.SpecgeoWarning` says so.

    Raises
    ------
    InputError
        For lengths or a template of the wrong shape, non-finite or non-positive lengths.
    ConvergenceError
        When the fit diverges.
    """
    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a Mesh (the connectivity), got {type(mesh).__name__}")
    lengths = np.asarray(lengths, dtype=np.float64)
    if lengths.shape != (len(mesh.edges),):
        raise InputError(f"need {len(mesh.edges)} edge lengths, got shape {lengths.shape}")
    if not (np.isfinite(lengths).all() and (lengths > 0).all()):
        raise InputError("edge lengths must be finite and positive")
    x0 = np.array(mesh.vertices if initial is None else initial, dtype=np.float64)
    if x0.shape != (mesh.n_vertices, 3) or not np.isfinite(x0).all():
        raise InputError(f"initial must be finite ({mesh.n_vertices}, 3) positions, got "
                         f"shape {x0.shape}")
    problem = _Stress(mesh.edges, lengths, x0.ravel(), damping)
    fit = least_squares(problem, x0.ravel(), jac=problem.jacobian, method="trf",
                        tr_solver="lsmr", tr_options=LSMR, max_nfev=max_nfev, xtol=1e-14,
                        ftol=1e-14, gtol=1e-14)
    if not np.isfinite(fit.x).all():
        raise ConvergenceError("the embedding fit diverged")
    X = fit.x.reshape(-1, 3)
    d = X[mesh.edges[:, 0]] - X[mesh.edges[:, 1]]
    error = float(np.max(np.abs(np.linalg.norm(d, axis=1) / lengths - 1)))
    if error > LENGTH_TOLERANCE:
        warnings.warn(f"the lengths are not embedded near the template: max relative "
                      f"edge-length misfit {error:.2g}", SpecgeoWarning, stacklevel=2)
    return EmbeddingResult(Mesh(X, mesh.faces), lengths, error, int(fit.njev))


def embedding_from_eigenpairs(mesh: Mesh, eigenvalues, eigenvectors, *, initial=None,
                              damping: float = 1e-6, max_nfev: int = 200) -> EmbeddingResult:
    """Vertex positions from eigenvalues and FEM-orthonormal eigenvectors: the metric
    (:func:`~specgeo.inverse.metric.metric_from_eigenpairs`, from the template's lengths),
    then its embedding nearest the template (:func:`embedding_from_metric`).

    Parameters
    ----------
    mesh : the connectivity the eigenvectors live on; its vertices are the template unless
        ``initial`` is given (they are not the answer: only the connectivity is known).
    eigenvalues : (k,) Neumann eigenvalues, ascending, ``λ₀ = 0`` included.
    eigenvectors : (n, k) eigenvectors, orthonormal in the unknown FEM mass.
    initial : (n, 3) template positions (default ``mesh.vertices``).
    damping : passed to both fits.
    max_nfev : Gauss–Newton budget of each fit.

    Returns
    -------
    :class:`EmbeddingResult` with ``metric`` set.

    Raises
    ------
    InputError
        As :func:`~specgeo.inverse.metric.metric_from_eigenpairs` and
        :func:`embedding_from_metric`.
    ConvergenceError
        When either fit fails.
    """
    template = mesh if initial is None else Mesh(initial, mesh.faces)
    metric = metric_from_eigenpairs(mesh, eigenvalues, eigenvectors,
                                    initial=edge_lengths(template), damping=damping,
                                    max_nfev=max_nfev)
    result = embedding_from_metric(mesh, metric.lengths, initial=template.vertices, damping=damping,
                                   max_nfev=max_nfev)
    result.metric = metric
    return result
