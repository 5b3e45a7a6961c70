"""Partial functional maps on generated shapes with a known cut: the slanted rank, the
identity recovered on a cut copy, the region, scale invariance, the CLI and bad input."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

import specgeo as sg
from specgeo.cli import main
from specgeo.correspondence import FunctionalMap, PointMap, zoomout
from specgeo.correspondence import evaluation as ev
from specgeo.correspondence.partial import (
    _probes,
    is_partial_pair,
    match_partial,
    partial_bases,
    partial_functional_map,
    partial_zoomout,
    relative_boundary_length,
    slanted_rank,
    slanted_weights,
    submesh,
)
from specgeo.datasets import rectangle_eigenvalues, tube_poses
from specgeo.errors import PartialShapeError, SpecgeoWarning
from specgeo.correspondence.evaluation import region_iou
from specgeo.mesh import write_mesh

K, K_INIT = 50, 20


@pytest.fixture(scope="module")
def cut_pair():
    """Part: pose 0 of the tube figure cut at x = 2.5 (its left ≈ 60 %); full: pose 1 (a
    near-isometric articulation, same vertices)."""
    poses = tube_poses(2, count=16)
    full = poses[1]
    part, kept = submesh(poses[0], poses[0].vertices[:, 0] < 2.5)
    return part, full, kept


@pytest.fixture(scope="module")
def result(cut_pair):
    part, full, _ = cut_pair
    return match_partial(part, full, K, k_init=K_INIT)


def test_slanted_rank_counts_eigenvalues_of_an_analytic_cut():
    """Unit square (Neumann) and its left half: r is the number of the half's eigenvalues
    π²(m²/0.25 + n²) at or below the square's k-th, and ≈ k/2 (Weyl)."""
    full, half = rectangle_eigenvalues(200), rectangle_eigenvalues(200, 0.5, 1.0)
    for k in (10, 30, 60):
        r = slanted_rank(half, full, k)
        assert r == np.count_nonzero(half <= full[k - 1] * (1 + 1e-12))
        assert abs(r - k / 2) <= 0.2 * k
    assert slanted_rank(full, full, 25) >= 25          # ties count: no part, no slant
    w = slanted_weights(10, 5, 5)
    assert w[0, 0] == 0 and w[4, 2] == 0 and w[8, 4] == 0 and w.max() == 1.0


def test_slanted_rank_of_a_mesh_cut_matches_the_true_map(cut_pair):
    """On the tube cut, the true functional map full → part (pullback of the identity)
    keeps its energy in the first ≈ r(k) part eigenfunctions: the slant of PFM."""
    part, full, kept = cut_pair
    s = 1 / np.sqrt(full.area)
    bp = sg.eigenbasis(sg.cotan_laplacian(sg.Mesh(part.vertices * s, part.faces)), 80)
    bf = sg.eigenbasis(sg.cotan_laplacian(sg.Mesh(full.vertices * s, full.faces)), 40)
    k = 30
    r = slanted_rank(bp.eigenvalues, bf.eigenvalues, k)
    ratio = part.area / full.area
    assert abs(r - k * ratio) <= 0.25 * k * ratio
    C = bp.eigenvectors.T @ (bp.mass @ bf.eigenvectors[kept, :k])        # (80, k)
    energy = (C ** 2).sum(axis=1)
    # rows beyond 1.5 r hold a small share; rows below r hold most of it
    assert energy[int(1.5 * r):].sum() < 0.1 * energy.sum()
    assert energy[:r].sum() > 0.8 * energy.sum()


@pytest.fixture(scope="module")
def bases(cut_pair):
    part, full, _ = cut_pair
    return partial_bases(part, full, K)


def test_partial_zoomout_recovers_the_identity_on_a_cut_copy(cut_pair, bases):
    """Start: the true map with a quarter of the part's vertices sent to random vertices
    (mean error ≈ 0.1), as a (r × k_init) pullback.  Partial ZoomOut must bring it to a few
    hundredths (the mean edge is ≈ 0.03·√area(full), so 0.03 is about one edge), clearly
    better than the square ZoomOut of the full pipeline from the same start."""
    part, full, kept = cut_pair
    bp, bf, _, _, _ = bases
    truth = PointMap(kept, full.n_vertices)
    noisy = kept.copy()
    rng = np.random.default_rng(0)
    bad = rng.choice(len(kept), len(kept) // 4, replace=False)
    noisy[bad] = rng.integers(0, full.n_vertices, len(bad))
    r = slanted_rank(bp.eigenvalues, bf.eigenvalues, K_INIT)
    C0 = bp.eigenvectors[:, :r].T @ (bp.mass @ bf.eigenvectors[noisy, :K_INIT])
    _, T = partial_zoomout(C0, bp, bf, K, step=2)
    x = np.arange(part.n_vertices)
    start = ev.geodesic_errors(full, PointMap(noisy, full.n_vertices), truth, x, geodesic="heat")
    err = ev.geodesic_errors(full, T, truth, x, geodesic="heat")
    square = bp.eigenvectors[:, :K_INIT].T @ (bp.mass @ bf.eigenvectors[noisy, :K_INIT])
    _, T_full = zoomout(FunctionalMap(square), bf.truncate(K), bp.truncate(K), K, step=2)
    err_full = ev.geodesic_errors(full, T_full, truth, x, geodesic="heat")
    assert start.mean() > 0.05
    assert err.mean() < 0.03
    assert err.mean() < 0.5 * err_full.mean()


def test_alternation_descends_from_the_true_region(cut_pair, bases):
    """PFM's alternation started from the true region: C has the slanted shape (k × r),
    the energy decreases at every alternation, and the region keeps most of its overlap
    (measured: IoU 0.61 — the descriptor data term lets it drift; see docs)."""
    _, full, kept = cut_pair
    bp, bf, _, N, _ = bases
    truth = np.zeros(full.n_vertices, bool)
    truth[kept] = True
    probes = _probes(bp, bf, 100)
    C, eta, energies = partial_functional_map(bp, bf, N, *probes, K_INIT, region=truth)
    assert C.shape == (K_INIT, slanted_rank(bp.eigenvalues, bf.eigenvalues, K_INIT))
    assert region_iou(eta, truth) > 0.5
    assert np.all(np.diff(energies) <= 1e-9 * abs(energies[0]))


def test_match_partial_outputs(cut_pair, result):
    part, full, _ = cut_pair
    assert result.pointmap.n_source == part.n_vertices
    assert result.pointmap.n_target == full.n_vertices
    assert result.area_ratio == pytest.approx(part.area / full.area)
    assert result.region.shape == (full.n_vertices,)
    assert result.region.min() >= 0 and result.region.max() <= 1
    # the area term holds the region's area near the part's (measured 0.48 for 0.65)
    assert result.info["region_area"] == pytest.approx(result.area_ratio, rel=0.35)
    assert result.source_features.shape[0] == part.n_vertices


@pytest.mark.parametrize("factor", [1e-3, 1e4])
def test_scale_invariance(cut_pair, result, factor):
    """Both shapes scaled by one factor: everything is computed after dividing by
    √area(full), so the map is the same up to the rounding of the scaling, which L-BFGS
    amplifies in the soft region to below 1e-2 (measured 0.0095)."""
    part, full, _ = cut_pair
    scaled = match_partial(sg.Mesh(part.vertices * factor, part.faces),
                           sg.Mesh(full.vertices * factor, full.faces), K, k_init=K_INIT)
    assert np.mean(scaled.pointmap.indices == result.pointmap.indices) > 0.99
    assert np.abs(scaled.region - result.region).max() < 0.05
    assert scaled.area_ratio == pytest.approx(result.area_ratio, rel=1e-9)


def test_bad_input(cut_pair):
    part, full, _ = cut_pair
    with pytest.raises(PartialShapeError, match="swapped"):
        match_partial(full, part, K)
    with pytest.raises(PartialShapeError, match="too few"):
        match_partial(submesh(full, np.arange(40))[0], full, K)
    # the part in millimetres, the full shape in metres: area ratio ~1e-7, not a silent
    # rank-1 map
    with pytest.raises(PartialShapeError, match="different units"):
        match_partial(sg.Mesh(part.vertices * 1e-3, part.faces), full, K)
    with pytest.raises(ValueError, match="k_init"):
        match_partial(part, full, K, k_init=K + 1)
    with pytest.raises(ValueError, match="no face"):
        submesh(full, [0, 1])
    assert is_partial_pair(part, full) and not is_partial_pair(full, full)


def test_submesh_keeps_the_largest_component():
    m = tube_poses(1, count=16)[0]
    x = m.vertices[:, 0]
    part, kept = submesh(m, (x < 1.0) | (x > 3.6))
    assert part.n_components == 1
    assert np.allclose(part.vertices, m.vertices[kept])
    assert part.area > 0.9 * m.area * np.mean(x < 1.0) / 2


@pytest.fixture(scope="module")
def files(cut_pair, tmp_path_factory):
    part, full, kept = cut_pair
    d = tmp_path_factory.mktemp("partial")
    write_mesh(d / "part.off", part)
    write_mesh(d / "full.off", full)
    np.savetxt(d / "gt.txt", kept, fmt="%d")
    return d


def run(*args):
    res = CliRunner().invoke(main, [str(a) for a in args])
    return res.exit_code, res.output


@pytest.mark.parametrize("flag", ["--partial", None])
def test_cli_partial_writes_map_region_and_json(files, flag, cut_pair):
    """--partial, and the automatic choice (area ratio 0.6 < 0.8 and a cut boundary)."""
    part, full, _ = cut_pair
    d = files
    args = ["match", d / "part.off", d / "full.off", "--out", d / "map.txt", "-k", K,
            "--k-init", K_INIT, "--region", d / "region.npy", "--gt", d / "gt.txt",
            "--samples", 100, "--json"] + ([flag] if flag else [])
    code, text = run(*args)
    assert code == 0, text
    obj = json.loads(text)
    assert obj["partial"] is True and obj["method"] == "partial"
    assert obj["area_ratio"] == pytest.approx(part.area / full.area)
    for key in ("mean_geodesic_error", "median_geodesic_error", "hit_rate", "cmc", "seconds"):
        assert key in obj
    m = np.loadtxt(d / "map.txt", dtype=np.int64)
    assert m.shape == (part.n_vertices,) and m.min() >= 0 and m.max() < full.n_vertices
    region = np.load(d / "region.npy")
    assert region.shape == (full.n_vertices,) and region.dtype == np.float64
    assert 0 <= region.min() and region.max() <= 1


def test_cli_partial_bad_input(files, tmp_path, cut_pair):
    part = cut_pair[0]
    d = files
    code, text = run("match", d / "full.off", d / "part.off", "--partial", "--out",
                     tmp_path / "m.txt", "-k", K, "--json")
    assert code == 2 and "swapped" in text and len(text.strip().splitlines()) == 1
    code, text = run("match", d / "full.off", d / "full.off", "--no-partial", "--region",
                     tmp_path / "r.npy", "--out", tmp_path / "m.txt", "-k", K)
    assert code == 2 and "--region" in text
    (tmp_path / "lm.txt").write_text("0 0\n1 1\n2 2\n")
    code, text = run("match", d / "part.off", d / "full.off", "--partial", "--landmarks",
                     tmp_path / "lm.txt", "--out", tmp_path / "m.txt", "-k", K, "--json")
    assert code == 2 and "--landmarks" in text
    write_mesh(tmp_path / "part_mm.off", sg.Mesh(part.vertices * 1e-3, part.faces))
    code, text = run("match", tmp_path / "part_mm.off", d / "full.off", "--out",
                     tmp_path / "m.txt", "-k", K)
    assert code == 2 and "different units" in text
    bad = (d / "part.off").read_text().splitlines()
    bad[2] = "nan 0 0"                                       # the first vertex line
    (tmp_path / "nan.off").write_text("\n".join(bad) + "\n")
    code, text = run("match", tmp_path / "nan.off", d / "full.off", "--partial", "--out",
                     tmp_path / "m.txt", "-k", K)
    assert code == 2 and "non-finite" in text


def test_cli_warns_when_a_part_is_given_in_larger_units(files, tmp_path, cut_pair):
    """SRC with a cut, 1e6× TGT's area: matched as whole shapes (it cannot be a part), with a
    warning that names the units."""
    part = cut_pair[0]
    write_mesh(tmp_path / "part_big.off", sg.Mesh(part.vertices * 1e3, part.faces))
    with pytest.warns(SpecgeoWarning, match="same units"):
        code, text = run("match", tmp_path / "part_big.off", files / "full.off", "--out",
                         tmp_path / "m.txt", "-k", K, "--method", "fmap", "--json")
    assert code == 0 and json.loads(text)["partial"] is False


def test_partial_pair_by_area_or_by_a_boundary_the_full_shape_lacks():
    sphere = sg.datasets.icosphere(3)
    z = sphere.vertices[:, 2]
    keep = np.flatnonzero(~(z[sphere.faces] > 0.8).any(axis=1))           # a cap cut off
    capped = sg.Mesh(sphere.vertices, sphere.faces[keep])
    ratio = capped.area / sphere.area
    assert 0.85 < ratio < 0.95                                           # above 0.8
    assert is_partial_pair(capped, sphere)                               # a cut sphere lacks
    # two open shapes with the same boundary (the cut sphere and a rotated copy) are whole
    rotated = sg.Mesh(capped.vertices[:, [1, 2, 0]], capped.faces)
    assert not is_partial_pair(rotated, capped)
    # the scale-free boundary length: a circle of radius ~0.6 on a sphere of area ~4π·0.9
    expected = 2 * np.pi * np.sqrt(1 - 0.8**2) / np.sqrt(capped.area)
    assert relative_boundary_length(capped) == pytest.approx(expected, rel=0.25)
    assert relative_boundary_length(sphere) == 0.0
