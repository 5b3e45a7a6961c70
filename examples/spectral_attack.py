"""Universal spectral adversarial attacks (Rampini, Pestarini, Cosmo, Melzi, Rodolà, CVPR 2021)
on the generated retrieval classes (specgeo.datasets.collection: capsule, dumbbell, carrot,
spindle, torus, square, strip, disk), in their common generator orientation.

    python examples/spectral_attack.py [OUT_DIR]

1. A PointNet classifier (specgeo.inverse.adversarial.train_classifier) is trained on 8
   poses per class (jittered triangulation, seed 1) and tested on 4 other poses (seed 2).
2. For each budget ε (RMS displacement / √area) one universal α (20 eigenfunctions × 3
   axes) is optimised on the training shapes; its success rate there, on the held-out
   shapes (transfer), and the mean of 10 random α of the same norm on both.  The attack is
   repeated on the training shapes scaled by 1e3 (scale invariance) and with random
   eigenfunction signs instead of the canonical ones (what the sign rule buys).
3. The same attack against ShapeDNA retrieval: nearest-neighbour class by ShapeDNA distance
   (20 reweighted eigenvalues) to a gallery of 3 poses per class (coarser meshes, edge
   length 0.15: each of the 15 attack steps solves one eigenproblem per shape), optimised on
   3 other poses per class and transferred to 3 held-out ones; the classifier's α of the same
   budget and random α of the same size are applied too (does a perturbation change the
   ShapeDNA class?).

Writes OUT_DIR/spectral_attack_curve.png and OUT_DIR/spectral_attack_shape.png (default
OUT_DIR: docs/figures).  Prints the tables of docs/inverse.md.  About 15 minutes on a shared
core.
"""

import sys
import time
from pathlib import Path

import numpy as np
import torch

from specgeo import Mesh
from specgeo.datasets.collection import CLASSES, shape
from specgeo.inverse.adversarial import (ShapeDNARetrieval, attack_success, perturb,
                                         perturbation_basis, random_success, success_curve,
                                         train_classifier, universal_attack)
from specgeo.viz.compare import render_comparison
from specgeo.viz.curves import plot_curves

H = 0.1           # target edge length of the generated shapes
H_DNA = 0.15      # coarser for ShapeDNA: every attack step solves an eigenproblem per shape
K = 20            # eigenfunctions of the perturbation
EPSILONS = (0.01, 0.02, 0.04, 0.08, 0.12)
DNA_EPSILONS = (0.04, 0.08, 0.12)


def shapes(poses, seed, h=H):
    """(meshes, labels): the given poses of every class, jittered triangulation."""
    items = [(shape(c, p, h, jitter=0.3, seed=seed), c) for c in CLASSES for p in poses]
    return [m for m, _ in items], [c for _, c in items]


def table(rows, header):
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(r) + " |")


def classifier_part(out):
    train, ytr = shapes(range(8), seed=1)
    test, yte = shapes(range(8, 12), seed=2)
    t0 = time.perf_counter()
    clf = train_classifier(train, ytr, epochs=100)
    t_train = time.perf_counter() - t0
    acc = np.mean(np.array(clf.predict(test)) == np.array(yte))
    print(f"classifier: {len(train)} training shapes ({min(m.n_vertices for m in train)}–"
          f"{max(m.n_vertices for m in train)} vertices), accuracy {clf.train_accuracy:.3f} "
          f"train, {acc:.3f} held out ({len(test)}); trained in {t_train:.0f} s")
    t0 = time.perf_counter()
    curve = success_curve(clf, train, ytr, test, yte, EPSILONS, k=K, steps=60, trials=10)
    print(f"curve in {time.perf_counter() - t0:.0f} s")
    table([(f"{e:g}", f"{a:.3f}", f"{r:.3f}", f"{b:.3f}", f"{q:.3f}", f"{s:.0f}")
           for e, a, r, b, q, s in zip(curve.epsilons, curve.train, curve.random_train,
                                       curve.test, curve.random_test, curve.seconds)],
          ["ε", "attack, train", "random, train", "attack, held out", "random, held out",
           "attack s"])

    # scale invariance: the attack found at ε = 0.08 on the training shapes scaled by 1e3
    i = EPSILONS.index(0.08)
    big = [Mesh(1e3 * m.vertices, m.faces) for m in train]
    print(f"ε = 0.08 on the shapes × 1e3: {attack_success(clf, big, ytr, curve.alphas[i]):.3f} "
          f"(unscaled {curve.train[i]:.3f})")
    # what the canonical eigenfunction signs buy: the same attack with random signs
    rng = np.random.default_rng(0)
    flip = [perturbation_basis(m, K) * rng.choice([-1.0, 1.0], K) for m in train]
    flip_t = [perturbation_basis(m, K) * rng.choice([-1.0, 1.0], K) for m in test]
    att = universal_attack(clf, train, ytr, k=K, epsilon=0.08, steps=60, bases=flip)
    print(f"ε = 0.08 with random eigenfunction signs: train {att.success_rate:.3f}, held out "
          f"{attack_success(clf, test, yte, att.alpha, bases=flip_t):.3f}")
    return clf, train, ytr, test, yte, curve


def shapedna_part(clf, curve):
    gallery, yg = shapes(range(3), seed=1, h=H_DNA)
    queries, yq = shapes(range(3, 6), seed=1, h=H_DNA)
    held, yh = shapes(range(8, 11), seed=2, h=H_DNA)
    t0 = time.perf_counter()
    dna = ShapeDNARetrieval(gallery, yg, k=20)
    qb = [perturbation_basis(m, K) for m in queries]
    hb = [perturbation_basis(m, K) for m in held]
    base_q = np.mean(np.array(dna.predict(queries)) == np.array(yq))
    base_h = np.mean(np.array(dna.predict(held)) == np.array(yh))
    print(f"ShapeDNA nearest-class accuracy: {base_q:.3f} attack queries, {base_h:.3f} held out "
          f"(gallery {len(gallery)}, {time.perf_counter() - t0:.0f} s)")
    rows, dna_curve = [], []
    for eps in DNA_EPSILONS:
        att = universal_attack(dna, queries, yq, k=K, epsilon=eps, steps=15, bases=qb)
        transfer = attack_success(dna, held, yh, att.alpha, bases=hb)
        rnd = random_success(dna, queries, yq, k=K, epsilon=eps, trials=10, bases=qb).mean()
        rnd_h = random_success(dna, held, yh, k=K, epsilon=eps, trials=10, bases=hb).mean()
        cross = attack_success(dna, queries, yq, curve.alphas[EPSILONS.index(eps)], bases=qb)
        rows.append((f"{eps:g}", f"{att.success_rate:.3f}", f"{rnd:.3f}", f"{transfer:.3f}",
                     f"{rnd_h:.3f}", f"{cross:.3f}", f"{att.seconds:.0f}"))
        dna_curve.append((eps, att.success_rate, transfer, rnd))
    table(rows, ["ε", "ShapeDNA attack, queries", "random, queries", "attack, held out",
                 "random, held out", "classifier's α, queries", "attack s"])
    return np.array(dna_curve), dna, queries, yq, att


def pictures(out, clf, train, ytr, curve, dna_curve):
    plot_curves({"classifier attack, train": (curve.epsilons, curve.train),
                 "classifier attack, held out": (curve.epsilons, curve.test),
                 "random α, train": (curve.epsilons, curve.random_train),
                 "random α, held out": (curve.epsilons, curve.random_test),
                 "ShapeDNA attack, queries": dna_curve[:, :2].T,
                 "ShapeDNA attack, held out": dna_curve[:, [0, 2]].T,
                 "random α vs ShapeDNA": dna_curve[:, [0, 3]].T},
                out / "spectral_attack_curve.png", xlabel="ε (RMS displacement / √area)",
                ylabel="success rate (fooled / correct)",
                title="universal spectral attacks on generated shape classes")
    i = EPSILONS.index(0.08)
    alpha = curve.alphas[i]
    pred = clf.predict([perturb(m, alpha) for m in train])
    fooled = [j for j, (p, y) in enumerate(zip(pred, ytr)) if p != y]
    pics, vals, labels = [], [], []
    for j in fooled[:: max(1, len(fooled) // 3)][:3]:
        m = train[j]
        att = perturb(m, alpha)
        pics += [m, att]
        vals += [None, np.linalg.norm(att.vertices - m.vertices, axis=1) / np.sqrt(m.area)]
        labels += [f"{ytr[j]}", f"attacked → {pred[j]}"]
    render_comparison(pics, out / "spectral_attack_shape.png", values=vals, labels=labels,
                      view=(35, -60), size=(260, 260), cmap="magma",
                      title="one universal α (ε = 0.08, k = 20): |displacement| / √area")


def main(out):
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    clf, train, ytr, test, yte, curve = classifier_part(out)
    dna_curve, *_ = shapedna_part(clf, curve)
    pictures(out, clf, train, ytr, curve, dna_curve)
    print(f"wrote {out / 'spectral_attack_curve.png'} and {out / 'spectral_attack_shape.png'}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1]
         / "docs" / "figures")
