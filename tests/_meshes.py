"""Small generated meshes shared by several test modules (importable because the root
conftest puts tests/ on sys.path; test modules must not import ``conftest`` by name)."""

import numpy as np
from scipy.spatial import Delaunay

from specgeo import Mesh
from specgeo.datasets import icosphere


def irregular_patch(n: int = 150, seed: int = 0) -> Mesh:
    """An open surface with irregular connectivity (no combinatorial symmetry): a Delaunay
    triangulation of random points of the unit square, lifted to z = 0.3 sin(2x) cos(3y)."""
    rng = np.random.default_rng(seed)
    corners = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], float)
    p = np.vstack([corners, rng.random((n - 4, 2))])
    tri = Delaunay(p).simplices
    z = 0.3 * np.sin(2 * p[:, 0]) * np.cos(3 * p[:, 1])
    return Mesh(np.column_stack([p, z]), tri)


def bumpy_sphere(subdivisions: int = 2, seed: int = 1, amplitude: float = 0.1) -> Mesh:
    """An icosphere with smooth random radial bumps: closed, no exact symmetry."""
    m = icosphere(subdivisions)
    rng = np.random.default_rng(seed)
    c = rng.standard_normal((6, 3))
    r = 1 + amplitude * np.tanh(m.vertices @ c.T).sum(1) / 3
    return Mesh(m.vertices * r[:, None], m.faces)


def book(pages: int = 3, n: int = 16, eps: float = 0.1, seed: int = 0,
         angles=None) -> Mesh:
    """``pages`` unit squares glued along one side (the spine, x = 0, 0 ≤ y ≤ 1): every spine
    edge is non-manifold (``pages`` faces).  Each page is the same Delaunay triangulation of
    the spine points (0, j/n), points (eps/n, (j + ½)/n) beside them and a jittered grid; with
    a small ``eps`` the angle facing each spine edge is near π (negative cotangent weights
    that only flips of the spine edges could remove).  Page p is rotated by 2πp/pages about
    the spine (x, y) ↦ (x cos θ, y, x sin θ) (or by ``angles[p]``).  Pages are flat, so the
    geodesic distance is analytic (:func:`book_distance`)."""
    h = 1.0 / n
    spine = np.column_stack([np.zeros(n + 1), np.arange(n + 1) * h])
    near = np.column_stack([np.full(n, eps * h), (np.arange(n) + 0.5) * h])
    gx, gy = np.meshgrid(np.arange(1, n + 1) * h, np.arange(n + 1) * h)
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    inside = (grid[:, 0] < 1 - 1e-9) & (grid[:, 1] > 1e-9) & (grid[:, 1] < 1 - 1e-9)
    grid[inside] += 0.2 * h * (np.random.default_rng(seed).random((inside.sum(), 2)) - 0.5)
    page = np.vstack([spine, near, grid])
    tri = Delaunay(page).simplices
    e1, e2 = page[tri[:, 1]] - page[tri[:, 0]], page[tri[:, 2]] - page[tri[:, 0]]
    clockwise = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    tri[clockwise] = tri[clockwise][:, [0, 2, 1]]
    s, rest = n + 1, page[n + 1:]
    vertices = [np.column_stack([np.zeros(s), spine[:, 1], np.zeros(s)])]
    faces = []
    for p in range(pages):
        theta = 2 * np.pi * p / pages if angles is None else angles[p]
        vertices.append(np.column_stack([rest[:, 0] * np.cos(theta), rest[:, 1],
                                         rest[:, 0] * np.sin(theta)]))
        faces.append(np.where(tri < s, tri, tri + p * len(rest)))
    return Mesh(np.vstack(vertices), np.vstack(faces))


def book_distance(mesh: Mesh, source: int, pages: int = 3) -> np.ndarray:
    """Exact geodesic distances on :func:`book` from a vertex: in the plane of the page on
    the same page (or from the spine), else through the spine, which unfolds the two pages
    into one plane: ``√((x₁ + x₂)² + (y₁ − y₂)²)`` with x the distance to the spine."""
    v = mesh.vertices
    x = np.hypot(v[:, 0], v[:, 2])
    page = np.round(np.mod(np.arctan2(v[:, 2], v[:, 0]), 2 * np.pi) / (2 * np.pi / pages))
    page = np.where(x < 1e-12, -1, page.astype(int) % pages)
    same = (page == page[source]) | (page < 0) | (page[source] < 0)
    return np.hypot(np.where(same, x - x[source], x + x[source]), v[:, 1] - v[source, 1])


def book_spectrum(pages: int, k: int) -> np.ndarray:
    """The first k Neumann eigenvalues of :func:`book` (continuity and Kirchhoff's condition,
    the normal derivatives summing to 0, on the spine): the same function on every page,
    π²(a² + b²); and the ``pages − 1`` combinations that sum to 0 across the pages, which
    vanish on the spine, π²((a + ½)² + b²)."""
    a, b = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
    same = np.pi**2 * (a**2 + b**2).ravel()
    odd = np.pi**2 * ((a + 0.5) ** 2 + b**2).ravel()
    return np.sort(np.concatenate([same, np.repeat(odd, pages - 1)]))[:k]


def tetrahedra_on_an_edge(subdivisions: int = 4, seed: int = 0) -> Mesh:
    """A closed non-manifold surface: two tetrahedra sharing one edge (four faces on each of
    its 2^subdivisions pieces), subdivided (trimesh) and jittered by 1 % of their size."""
    import trimesh

    v = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.9, 0.1], [0.5, 0.3, 0.8], [0.5, -0.9, 0.2],
                  [0.5, -0.2, -0.8]], float)
    f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3],
                  [0, 1, 4], [0, 5, 1], [0, 4, 5], [1, 5, 4]])
    for _ in range(subdivisions):
        v, f = trimesh.remesh.subdivide(v, f)
    return Mesh(v + 0.01 * np.random.default_rng(seed).standard_normal(v.shape), f)
