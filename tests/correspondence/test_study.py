"""The eigenfunction-count study of [Study]: specgeo.correspondence.study."""

import csv
import json

import numpy as np
import pytest

from specgeo.correspondence import PointMap
from specgeo.correspondence.evaluation import geodesic_errors, hit_rate, match_ranks
from specgeo.correspondence.pipeline import match
from specgeo.correspondence.study import _GeodesicRows, eigen_counts, pair_scores, run_study
from specgeo.datasets import tube_poses
from specgeo.mesh import Mesh, write_mesh
from specgeo.operators import cotan_laplacian
from specgeo.spectrum import eigenbasis

GRID = [3, 4, 6, 10, 20, 50]


@pytest.fixture(scope="module")
def poses():
    return tube_poses(3, count=16, seed=2)                       # 594 vertices each


@pytest.fixture(scope="module")
def study(poses, tmp_path_factory):
    folder = tmp_path_factory.mktemp("class")
    for i, m in enumerate(poses):
        write_mesh(folder / f"pose{i}.off", m)
    calls = []
    result = run_study(folder, folder / "out", k=GRID, samples=200,
                       progress=lambda done, total, msg: calls.append((done, total)))
    return folder, result, calls


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_outputs_exist_and_agree(study):
    folder, result, calls = study
    out = folder / "out"
    for name in ("per_pair.csv", "summary.csv", "eigenfunction_errors.csv", "study.json"):
        assert (out / name).stat().st_size > 0
    for name in ("hit_rate.png", "cmc.png", "eigenfunction_errors.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert calls == [(i, 6) for i in range(1, 7)]                  # 6 ordered pairs
    rows = read_csv(out / "per_pair.csv")
    assert len(rows) == 2 * 6 * len(GRID)
    # the summary is the mean of the per-pair table (same floats, 1e-12)
    for s in read_csv(out / "summary.csv"):
        sel = [r for r in rows if r["descriptor"] == s["descriptor"] and r["n_eig"] == s["n_eig"]]
        assert len(sel) == 6
        assert np.isclose(float(s["hit_rate_mean"]), np.mean([float(r["hit_rate"]) for r in sel]),
                          rtol=1e-12)
        assert np.isclose(float(s["cmc_max"]), max(float(r["cmc"]) for r in sel), rtol=1e-12)
    saved = json.loads((out / "study.json").read_text())
    assert saved["summary"] == result["summary"] and saved["n_eig"] == GRID
    ef = read_csv(out / "eigenfunction_errors.csv")
    assert len(ef) == 6 * 25 and {int(r["i"]) for r in ef} == set(range(1, 26))


def test_hit_rate_rises_with_the_number_of_eigenfunctions(study):
    # [Study]: few eigenfunctions match worse; on this class (measured, 200 samples)
    # HKS 0.67 → 0.77 and WKS 0.82 → 0.89 from Ñ = 3 to 50: require a rise of 0.03
    _, result, _ = study
    for d in ("hks", "wks"):
        hr = result["summary"][d]["hit_rate"]
        assert hr[-1] > hr[0] + 0.03
        assert result["summary"][d]["cmc"][-1] > result["summary"][d]["cmc"][0]


def test_pair_scores_are_the_dense_pipeline_and_evaluation(poses):
    # oracle: the study's per-sample matches are pipeline.match's dense map at the samples,
    # its ranks evaluation.match_ranks, its hit rate that of evaluation.geodesic_errors
    src, tgt = poses[0], poses[1]
    bs, bt = (eigenbasis(cotan_laplacian(m), k=30) for m in (src, tgt))
    truth = PointMap.identity(src.n_vertices)
    samples = np.arange(0, src.n_vertices, 7)
    for kind in ("hks", "wks"):
        hr, _, predicted, ranks = pair_scores(bs, bt, truth, kind, 30, samples,
                                              _GeodesicRows(tgt, "heat"))
        dense = match(bs, bt, method=kind, k=30)
        assert np.array_equal(predicted, dense.pointmap.indices[samples])
        ref = match_ranks(dense.source_features, dense.target_features, truth, samples,
                          metric=lambda a, b: dense.metric(a, b))
        assert np.array_equal(ranks, ref)
        err = geodesic_errors(tgt, dense.pointmap, truth, samples, geodesic="heat")
        assert hr == hit_rate(err)


def test_map_files_give_the_same_study_as_identity(poses, tmp_path):
    # renumbering the target and giving the renumbering as the map file changes nothing for
    # the direction pose0 → pose1 (same source samples; hit rates are fractions of 100)
    a, b = poses[0], poses[1]
    perm = np.random.default_rng(0).permutation(b.n_vertices)
    inv = np.argsort(perm)
    b_perm = Mesh(b.vertices[inv], perm[b.faces])                # vertex i of b is perm[i]
    plain, renumbered, maps = (tmp_path / n for n in ("plain", "renumbered", "maps"))
    for f in (plain, renumbered, maps):
        f.mkdir()
    write_mesh(plain / "a.off", a)
    write_mesh(plain / "b.off", b)
    write_mesh(renumbered / "a.off", a)
    write_mesh(renumbered / "b.off", b_perm)
    PointMap(perm, a.n_vertices).save(maps / "a__b.txt")
    PointMap(inv, a.n_vertices).save(maps / "b__a.txt")
    kw = dict(k=[5, 20], samples=100, descriptors=("wks",))
    r1 = run_study(plain, tmp_path / "o1", **kw)
    r2 = run_study(renumbered, tmp_path / "o2", gt=maps, **kw)
    first = lambda r: [(p["n_eig"], p["hit_rate"], p["cmc"]) for p in r["pairs"]  # noqa: E731
                       if p["source"] == "a"]
    assert np.allclose(first(r1), first(r2), atol=1e-12)


def test_eigen_counts():
    grid = eigen_counts(1000)
    assert list(grid[:23]) == list(range(3, 26)) and grid[-1] == 1000
    assert np.all(np.diff(np.log(grid[23:])) < np.log(1.5))        # log steps, ~10/decade
    assert list(eigen_counts(10)) == list(range(3, 11))
    with pytest.raises(ValueError, match="≥ 3"):
        eigen_counts(2)


def test_bad_input(poses, tmp_path):
    with pytest.raises(ValueError, match="at least 2"):
        run_study(tmp_path, tmp_path / "out")
    write_mesh(tmp_path / "a.off", poses[0])
    write_mesh(tmp_path / "b.off", tube_poses(1, count=12)[0])
    with pytest.raises(ValueError, match="equal vertex counts"):
        run_study(tmp_path, tmp_path / "out")
    with pytest.raises(ValueError, match="missing"):
        run_study(tmp_path, tmp_path / "out", gt=tmp_path)
    with pytest.raises(ValueError, match="subset"):
        run_study(tmp_path, tmp_path / "out", descriptors=("gps",))
    with pytest.raises(ValueError, match="increasing"):
        run_study(tmp_path, tmp_path / "out", k=[10, 5])
