"""Deformed shapes for invariance tests: isometric bending of a planar sheet, rigid motions.

:func:`bend` rolls a planar mesh (z = 0) around the y axis along a plane curve
``C(s) = (X(s), Z(s))`` parametrized by arc length, given by its tangent angle θ(s):
``X(s) = ∫₀ˢ cos θ``, ``Z(s) = ∫₀ˢ sin θ`` (Gauss–Legendre quadrature, exact to rounding).
A vertex ``(s, y)`` goes to ``(X(s), y, Z(s))``: the continuous map is an isometry of the
strip onto the developable surface ``C × ℝ`` (same intrinsic metric, same connectivity), and
only the straight edges change, as chords of the curve: by Schur's comparison theorem an edge
of extents (Δs, Δy) keeps ``0 ≤ ℓ_flat² − ℓ_bent² ≤ κ_max² Δs⁴ / 12`` (κ = θ' the curvature),
a second-order change.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.spatial.transform import Rotation

from ..mesh.core import Mesh
from .primitives import rectangle

PROFILES = ("arc", "wave")
_NODES, _WEIGHTS = leggauss(16)


def tangent_angle(u, profile: str = "arc", angle: float = np.pi, waves: float = 1.0):
    """θ at the normalized arc length ``u = s / length ∈ [0, 1]``: ``angle · u`` for a
    circular ``"arc"`` (total turning ``angle``, radius ``length / angle``), or
    ``angle · sin(2π · waves · u)`` for a ``"wave"`` (peak slope angle ``angle``)."""
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {PROFILES}, got {profile!r}")
    u = np.asarray(u, dtype=np.float64)
    return angle * u if profile == "arc" else angle * np.sin(2 * np.pi * waves * u)


def bend(mesh: Mesh, profile: str = "arc", angle: float = np.pi, waves: float = 1.0) -> Mesh:
    """The planar ``mesh`` bent isometrically along x (module docstring; profiles as
    :func:`tangent_angle`, with s = x − min x over the length of the mesh in x).

    Parameters
    ----------
    mesh : Mesh
        An embedded planar mesh in z = 0 with an extent along x.
    profile : {"arc", "wave"}, default "arc"
        The bend profile.
    angle : float, default π
        Total turning (arc) or peak slope angle (wave), in radians.
    waves : float, default 1.0
        Number of periods of the wave profile.

    Returns
    -------
    Mesh
        The bent mesh (x, z bent, y kept), same faces; isometric to ``mesh``.

    Raises
    ------
    ValueError
        An intrinsic or non-planar mesh, no extent along x, a non-finite angle or waves, or
        an unknown profile.
    """
    if mesh.face_lengths is not None:
        raise ValueError("bend() needs an embedded mesh, not one with intrinsic face_lengths")
    v = mesh.vertices
    if np.abs(v[:, 2]).max() > 0:
        raise ValueError("bend() needs a planar mesh in z = 0")
    if not (np.isfinite(angle) and np.isfinite(waves)):
        raise ValueError("angle and waves must be finite")
    s = v[:, 0] - v[:, 0].min()
    length = s.max()
    if not length > 0:
        raise ValueError("the mesh has no extent along x")
    knots, where = np.unique(s, return_inverse=True)
    a, b = knots[:-1, None], knots[1:, None]
    x = 0.5 * (b - a) * _NODES + 0.5 * (a + b)                   # (intervals, nodes)
    theta = tangent_angle(x / length, profile, angle, waves)
    half = 0.5 * (b - a)
    steps = np.stack([(half * np.cos(theta) * _WEIGHTS).sum(1),
                      (half * np.sin(theta) * _WEIGHTS).sum(1)], axis=1)
    curve = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])[where.ravel()]
    return Mesh(np.column_stack([curve[:, 0], v[:, 1], curve[:, 1]]), mesh.faces)


def bent_sheet(a: float = 1.0, b: float = 0.6, n: int = 16, profile: str = "arc",
               angle: float = np.pi, waves: float = 1.0) -> Mesh:
    """``rectangle(a, b, n)`` bent by :func:`bend`; the flat sheet has the same vertices
    (in order) and faces, so vertex-wise comparisons are meaningful.

    Parameters
    ----------
    a, b, n
        As for :func:`~specgeo.datasets.rectangle`.
    profile, angle, waves
        As for :func:`bend`.

    Returns
    -------
    Mesh
        The bent sheet.
    """
    return bend(rectangle(a, b, n), profile, angle, waves)


def rigid_motion(mesh: Mesh, seed=None) -> Mesh:
    """``mesh`` under a random rotation (uniform on SO(3)) and a random translation of the
    order of its bounding-box diagonal; intrinsic ``face_lengths`` are kept.

    Parameters
    ----------
    mesh : Mesh
        The mesh to move.
    seed : int or numpy.random.Generator, optional
        Seed of the motion.

    Returns
    -------
    Mesh
        The moved mesh, same faces (isometric to ``mesh``).
    """
    rng = np.random.default_rng(seed)
    rot = Rotation.random(random_state=rng).as_matrix()
    v = mesh.vertices
    shift = rng.normal(size=3) * np.linalg.norm(v.max(axis=0) - v.min(axis=0))
    return Mesh(v @ rot.T + shift, mesh.faces, face_lengths=mesh.face_lengths)


__all__ = ["bend", "bent_sheet", "rigid_motion", "tangent_angle", "PROFILES"]
