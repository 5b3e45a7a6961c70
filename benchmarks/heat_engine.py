"""The users of the backward-Euler heat engine (:class:`specgeo.kernels.HeatSolver`): one
call each, after a warm-up, printed as JSON ``{call: seconds}``.

* ``backward_euler`` on icosphere(5) (10 242 vertices), FEM mass, the coordinates as three
  functions, three times, 16 steps;
* ``implicit_smoothing`` of a noisy icosphere(5), t = 1e-4, 10 iterations;
* ``wasserstein_distance`` between two bumps on icosphere(4) (2 562 vertices), euler heat,
  16 steps, debiased.

To compare two versions, run this file with each tree first on ``PYTHONPATH``, interleaved,
several times, and take medians (docs/architecture.md, "Module map", has the table).
"""

import json
import time

import numpy as np

from specgeo.datasets import icosphere
from specgeo.distances import wasserstein_distance
from specgeo.kernels import backward_euler
from specgeo.mesh import Mesh
from specgeo.operators import cotan_laplacian
from specgeo.processing.smoothing import implicit_smoothing


def timed(fn) -> float:
    fn()                                        # warm-up: imports, caches
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def main() -> dict:
    big = icosphere(5)
    op = cotan_laplacian(big, mass="fem")
    rng = np.random.default_rng(0)
    noisy = Mesh(big.vertices * (1 + 0.01 * rng.standard_normal((big.n_vertices, 1))),
                 big.faces)
    mid = icosphere(4)
    x = mid.vertices
    mu0 = np.exp(-((x - [0, 0, 1]) ** 2).sum(1) / 0.1)
    mu1 = np.exp(-((x - [0, 1, 0]) ** 2).sum(1) / 0.1)
    return {
        "backward_euler": timed(lambda: backward_euler(op, big.vertices, [1e-3, 1e-2, 1e-1],
                                                       steps=16)),
        "implicit_smoothing": timed(lambda: implicit_smoothing(noisy, 1e-4, iterations=10)),
        "wasserstein_distance": timed(lambda: wasserstein_distance(mid, mu0, mu1)),
    }


if __name__ == "__main__":
    print(json.dumps(main()))
