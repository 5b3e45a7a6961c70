"""Sparse factorization backends for ``L − σB`` (the shift-invert matrix), side by side.

Measures factorization time, one-vector and 64-vector solve times and the residual for
CHOLMOD (through the ``cholespy`` wheel, and through ``cvxopt.cholmod``: AMD only, the heat
geodesics' backend), SciPy's SuperLU with the MMD(AᵀA + A) ordering
(what specgeo uses when Cholesky is unavailable) and with SciPy's default COLAMD ordering.
scikit-sparse (the other CHOLMOD binding) has no wheel for this platform: 0.5 fails to
build and 0.4.16 needs Debian's libsuitesparse-dev, which the two-command set-up cannot
install, so it is not measured.

    python benchmarks/factorization.py [--sizes 5,6,7] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.sparse.linalg as spla

from specgeo.datasets import icosphere
from specgeo.linalg import factorize
from specgeo.operators import cotan_laplacian
from specgeo.spectrum import default_shift


def backends():
    yield "cholespy (CHOLMOD)", lambda a: factorize(a, "cholespy").solve
    yield "cvxopt (CHOLMOD, AMD)", lambda a: factorize(a, "cvxopt").solve
    yield "SuperLU, MMD(AᵀA+A)", lambda a: factorize(a, "superlu").solve
    yield "SuperLU, COLAMD", lambda a: spla.splu(a).solve


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="5,6,7")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print("| n | backend | factorize s | 1 solve ms | 64 solves ms | residual |")
    print("| --- | --- | --- | --- | --- | --- |")
    rng = np.random.default_rng(0)
    for s in map(int, args.sizes.split(",")):
        op = cotan_laplacian(icosphere(s))
        a = (op.stiffness - default_shift(op.mass) * op.mass).tocsc()
        b1, b64 = rng.standard_normal(a.shape[0]), rng.standard_normal((a.shape[0], 64))
        for name, make in backends():
            tf, t1, t64 = [], [], []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                solve = make(a)
                tf.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                x = solve(b1)
                t1.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                solve(b64)
                t64.append(time.perf_counter() - t0)
            res = np.linalg.norm(a @ x - b1) / np.linalg.norm(b1)
            print(f"| {a.shape[0]} | {name} | {np.median(tf):.3f} | {1e3 * np.median(t1):.1f} | "
                  f"{1e3 * np.median(t64):.0f} | {res:.1e} |", flush=True)


if __name__ == "__main__":
    main()
