"""A procedural near-isometric class with known correspondence: a bendable tube figure.

:func:`tube_figure` is a closed, asymmetric "finger": a capsule along x whose radius varies
along its length (thick at one end), with an elliptic cross-section and two bumps placed
so that no rotation or reflection maps the surface to itself (so its low eigenvalues are
simple and a correspondence has no symmetric ambiguity).  :func:`articulate` bends it at
joints: the centre line keeps its length, each cross-section turns rigidly with the local
tangent, so the deformation is an isometry of the centre line and only stretches the
surface by ``O(radius · curvature)`` elsewhere — near-isometric, like a finger or a limb.

All poses share the rest pose's connectivity, so vertex i corresponds to vertex i.
"""

from __future__ import annotations

import numpy as np
from ..mesh import Mesh


def _capsule(length: float, radius: float, count: int) -> np.ndarray:
    """Vertices and faces of a capsule along x from 0 to ``length``: rings of ``count``
    vertices spaced ``2πr/count`` along the meridian (a hemisphere, a cylinder, a
    hemisphere), alternate rings turned by half a step, one vertex at each pole."""
    h = 2 * np.pi * radius / count
    cyl = length - 2 * radius
    meridian = np.pi * radius + cyl
    n_rings = max(3, int(round(meridian / h)))
    s = np.linspace(0, meridian, n_rings + 2)[1:-1]               # arc length of each ring
    q = np.pi * radius / 2                                        # quarter meridian
    x = np.where(s < q, radius * (1 - np.cos(s / radius)),
                 np.where(s <= q + cyl, radius + (s - q),
                          length - radius * (1 - np.cos((meridian - s) / radius))))
    r = np.where(s < q, radius * np.sin(s / radius),
                 np.where(s <= q + cyl, radius, radius * np.sin((meridian - s) / radius)))
    ang = 2 * np.pi * (np.arange(count)[None, :] + 0.5 * (np.arange(n_rings)[:, None] % 2)) / count
    ring = np.stack([np.repeat(x[:, None], count, 1), r[:, None] * np.cos(ang),
                     r[:, None] * np.sin(ang)], axis=-1).reshape(-1, 3)
    v = np.vstack([[0.0, 0.0, 0.0], ring, [length, 0.0, 0.0]])
    idx = 1 + np.arange(n_rings * count).reshape(n_rings, count)
    nxt = np.roll(idx, -1, axis=1)
    faces = [np.column_stack([np.zeros(count, int), nxt[0], idx[0]]),
             np.column_stack([np.full(count, len(v) - 1), idx[-1], nxt[-1]])]
    for i in range(n_rings - 1):
        a, b, a1, b1 = idx[i], nxt[i], idx[i + 1], nxt[i + 1]
        if i % 2 == 0:          # ring i+1 is turned forward by half a step
            faces += [np.column_stack([a, b, a1]), np.column_stack([b, b1, a1])]
        else:
            faces += [np.column_stack([a, b1, a1]), np.column_stack([a, b, b1])]
    return v, np.vstack(faces)


def tube_figure(length: float = 4.0, radius: float = 0.3, count: int = 40) -> Mesh:
    """The rest pose: a capsule of ``length`` along x (from 0 to ``length``) with
    ``count`` vertices around, reshaped asymmetrically (see the module docstring).
    ``count = 40`` gives about 3 000 vertices.

    Parameters
    ----------
    length : float, default 4.0
        Length along x, > 0.
    radius : float, default 0.3
        The capsule's radius before reshaping, in (0, length/2).
    count : int, default 40
        Vertices around each ring, ≥ 8.

    Returns
    -------
    Mesh
        The closed rest pose (genus 0, no symmetry).

    Raises
    ------
    ValueError
        A parameter out of range.
    """
    if not (length > 0 and 0 < radius < length / 2 and count >= 8):
        raise ValueError(f"need length > 0, 0 < radius < length/2, count ≥ 8; got "
                         f"{length}, {radius}, {count}")
    v, faces = _capsule(length, radius, count)
    u = v[:, 0] / length
    profile = 1.0 + 0.3 * (1.0 - u) ** 2                           # thicker at x = 0
    v[:, 1] *= 1.4 * profile                                        # elliptic section
    v[:, 2] *= 0.7 * profile
    for (cx, cy, cz), height in (((0.3, 0.6, 0.35), 0.45), ((0.72, -0.3, 0.6), 0.35)):
        d2 = (u - cx) ** 2 * (length / radius) ** 2 / 4 + (          # bumps off the axis
            (v[:, 1] / radius - 2 * cy) ** 2 + (v[:, 2] / radius - 2 * cz) ** 2) / 4
        v[:, 1:] *= (1.0 + height * np.exp(-4.0 * d2))[:, None]
    return Mesh(v, faces)


def articulate(mesh: Mesh, joints=(0.35, 0.7), angles=(0.6, -0.5), width: float = 0.25,
               length: float | None = None) -> Mesh:
    """Bend a figure made by :func:`tube_figure` at ``joints`` (fractions of its length)
    by ``angles`` (radians, in the xy-plane), each bend spread smoothly over ``width``
    (fraction of the length).  The centre line keeps its length exactly.

    Parameters
    ----------
    mesh : Mesh
        A figure along x (from :func:`tube_figure`).
    joints : sequence of float, default (0.35, 0.7)
        Bend positions, as fractions of the length.
    angles : sequence of float, default (0.6, -0.5)
        One bend angle per joint, in radians.
    width : float, default 0.25
        The spread of each bend, as a fraction of the length.
    length : float, optional
        The figure's length; default its extent in x.

    Returns
    -------
    Mesh
        The bent figure, same faces and vertex order (near-isometric to ``mesh``).

    Raises
    ------
    ValueError
        Not one angle per joint.
    """
    joints, angles = np.atleast_1d(joints), np.atleast_1d(angles)
    if joints.shape != angles.shape:
        raise ValueError("give one angle per joint")
    v = mesh.vertices
    L = float(v[:, 0].max() - v[:, 0].min()) if length is None else length
    x0 = v[:, 0].min()
    s = np.linspace(x0, x0 + L, 4001)                   # centre-line samples

    def theta(x):
        z = (x[..., None] - x0 - joints * L) / (width * L)
        return ((0.5 * (1 + np.tanh(z))) * angles).sum(axis=-1)

    th = theta(s)
    # centre line c(s) = ∫ (cos θ, sin θ) ds by the trapezoid rule (arc length preserved)
    ds = np.diff(s)
    cx = np.concatenate([[x0], x0 + np.cumsum(0.5 * (np.cos(th[1:]) + np.cos(th[:-1])) * ds)])
    cy = np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(th[1:]) + np.sin(th[:-1])) * ds)])
    t = theta(v[:, 0])
    px, py = np.interp(v[:, 0], s, cx), np.interp(v[:, 0], s, cy)
    # the cross-section offset (y, z) turns with the tangent: y along the normal (−sin, cos)
    out = np.column_stack([px - np.sin(t) * v[:, 1], py + np.cos(t) * v[:, 1], v[:, 2]])
    return Mesh(out, mesh.faces)


def tube_poses(n_poses: int = 4, count: int = 40, seed: int = 0) -> list[Mesh]:
    """The rest pose followed by ``n_poses − 1`` random articulations (angles uniform in
    ±0.7 rad at the two joints): a class of near-isometric shapes with identity maps.

    Parameters
    ----------
    n_poses : int, default 4
        Number of shapes, the rest pose included.
    count : int, default 40
        Vertices around each ring (:func:`tube_figure`).
    seed : int, default 0
        Seed of the random angles.

    Returns
    -------
    list of Mesh
        The poses, with equal vertex order (the ground-truth map is the identity).
    """
    rest = tube_figure(count=count)
    rng = np.random.default_rng(seed)
    return [rest] + [articulate(rest, angles=rng.uniform(-0.7, 0.7, 2))
                     for _ in range(n_poses - 1)]
