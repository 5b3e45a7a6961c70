"""Robustness of the spectral watermark (Ohbuchi) on FAUST tr_reg_000: bit-error rate of 32
embedded bits after white noise and after smoothing, with the distortion they add.

    python examples/watermark_robustness.py
"""

from pathlib import Path

import numpy as np

from specgeo import read_mesh
from specgeo.processing import (bit_error_rate, detect_watermark, embed_watermark,
                                implicit_smoothing, laplacian_smoothing, taubin_smoothing)
from specgeo.processing.compression import combinatorial_basis

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
mesh = read_mesh(DATA / "faust" / "tr_reg_000.off")
bits = np.random.default_rng(1).integers(0, 2, 32)
band = (1, 1 + 8 * 32)
basis = combinatorial_basis(mesh, band[1])
diag = np.linalg.norm(np.ptp(mesh.vertices, axis=0))
rng = np.random.default_rng(0)


def rms(a, b):
    return np.sqrt(((a - b) ** 2).sum(1).mean()) / diag


print("| strength | attack | RMS / diag it adds | bit errors / 32 |")
print("|---|---|---|---|")
for strength in (5e-4, 1e-3, 2e-3):
    marked = embed_watermark(mesh, bits, key=7, strength=strength, band=band, basis=basis)
    attacks = {"none (embedding)": (marked.vertices, mesh.vertices)}
    for s in (1e-4, 3e-4, 1e-3):
        noise = s * diag * rng.standard_normal(marked.vertices.shape)
        attacks[f"noise σ = {s:g}·diag"] = (marked.vertices + noise, marked.vertices)
    for i in (1, 3, 10):
        smoothed = laplacian_smoothing(marked, alpha=0.5, iterations=i)
        attacks[f"umbrella ×{i}"] = (smoothed.vertices, marked.vertices)
    attacks["Taubin ×10"] = (taubin_smoothing(marked, iterations=10).vertices, marked.vertices)
    attacks["implicit t = 1e-4"] = (implicit_smoothing(marked, 1e-4).vertices, marked.vertices)
    for name, (x, before) in attacks.items():
        found = detect_watermark(mesh, x, 32, key=7, band=band, basis=basis)[0]
        print(f"| {strength:g} | {name} | {rms(x, before):.2e} | "
              f"{32 * bit_error_rate(found, bits):.0f} |")
