"""``specgeo match``: the map file, the JSON keys (a contract), pictures and bad input."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from specgeo.cli import main
from specgeo.datasets import icosphere, tube_poses
from specgeo.mesh import Mesh, write_mesh


N = 594  # vertices of tube_poses(count=16)


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    d = tmp_path_factory.mktemp("match")
    paths = []
    for i, m in enumerate(tube_poses(2, count=16)):
        assert m.n_vertices == N
        paths.append(d / f"tube_{i}.off")
        write_mesh(paths[-1], m)
    return paths


def run(*args):
    res = CliRunner().invoke(main, [str(a) for a in args])
    return res.exit_code, res.output


def test_match_writes_the_map_and_the_metrics(pair, tmp_path):
    out = tmp_path / "map.txt"
    code, text = run("match", *pair, "--gt", "identity", "--out", out, "-k", 40, "--k-init", 12,
                     "--samples", 100, "--json", "--render", tmp_path / "map.png")
    assert code == 0, text
    obj = json.loads(text)
    for key in ("mean_geodesic_error", "median_geodesic_error", "hit_rate", "cmc", "seconds",
                "error_up_to_symmetry"):
        assert key in obj
    assert obj["error_up_to_symmetry"] <= obj["mean_geodesic_error"]
    assert obj["flipped"] is False
    m = np.loadtxt(out, dtype=np.int64)
    assert m.shape == (N,) and m.min() >= 0 and m.max() < N
    assert obj["mean_geodesic_error"] < 0.03 and obj["hit_rate"] > 0.95
    assert obj["render"] == str(tmp_path / "map.png") and (tmp_path / "map.png").stat().st_size


def test_render_folder_form_still_works_with_a_deprecation_line(pair, tmp_path):
    res = CliRunner().invoke(main, [str(a) for a in ("match", *pair, "--out", tmp_path / "m.txt",
                                                     "-k", 20, "--k-init", 10, "--json",
                                                     "--render", tmp_path / "pics")])
    assert res.exit_code == 0, res.output
    assert "deprecated" in res.stderr
    pictures = json.loads(res.stdout)["render"]
    assert len(pictures) == 1 and pictures[0].startswith(str(tmp_path / "pics"))
    assert pictures[0].endswith("tube_0_to_tube_1_zoomout.png")


def test_a_scaled_copy_gives_the_same_map_and_a_mirrored_truth_is_a_flip(pair, tmp_path):
    """TOSCA-like units (× 100) give the same map file; a ground truth composed with the
    target's symmetry reports ``flipped`` with the small error up to the symmetry."""
    from specgeo.mesh import read_mesh

    big = []
    for i, p in enumerate(pair):
        m = read_mesh(p)
        big.append(tmp_path / f"big_{i}.off")
        write_mesh(big[-1], Mesh(100 * m.vertices, m.faces))
    outs = [tmp_path / "a.txt", tmp_path / "b.txt"]
    for shapes, out in zip((pair, big), outs):
        code, text = run("match", *shapes, "--out", out, "-k", 40, "--json")
        assert code == 0, text
    assert np.array_equal(np.loadtxt(outs[0]), np.loadtxt(outs[1]))
    # the tube figure's left–right symmetry; the truth T* = S: the map is then "flipped"
    m = read_mesh(pair[1])
    sym = tmp_path / "sym.txt"
    from scipy.spatial import cKDTree
    np.savetxt(sym, cKDTree(m.vertices).query(m.vertices * [1, 1, -1])[1], fmt="%d")
    code, text = run("match", *pair, "--gt", sym, "--symmetry", sym, "--out", outs[0],
                     "-k", 40, "--samples", 100, "--json")
    assert code == 0, text
    obj = json.loads(text)
    assert obj["flipped"] is True and obj["error_up_to_symmetry"] < 0.05 < obj["mean_geodesic_error"]


@pytest.mark.parametrize("make, message", [
    (lambda d, p: ["match", p[0], d / "sphere.off", "--gt", "identity"], "equal vertex counts"),
    (lambda d, p: ["match", *p, "--gt", d / "short.txt"], "entries"),
    (lambda d, p: ["match", *p, "--gt", d / "range.txt"], "out of range"),
    (lambda d, p: ["match", *p, "-k", 100000], "-k"),
    (lambda d, p: ["match", *p, "--landmarks", d / "lm.txt", "--method", "hkc"], "out of range"),
    (lambda d, p: ["match", d / "two.off", p[1]], "2 connected components"),
    (lambda d, p: ["match", p[0], d / "fin.off"], "non-manifold edges"),
    (lambda d, p: ["match", p[0], d / "loose.off"], "belong to no face"),
])
def test_bad_input(pair, tmp_path, make, message):
    write_mesh(tmp_path / "sphere.off", icosphere(1))
    (tmp_path / "short.txt").write_text("0\n1\n")
    (tmp_path / "range.txt").write_text("\n".join(["99999"] * N) + "\n")
    (tmp_path / "lm.txt").write_text("0 0\n1 999999\n2 2\n")
    s = icosphere(1)
    write_mesh(tmp_path / "two.off", Mesh(np.vstack([s.vertices, s.vertices + 3]),
                                         np.vstack([s.faces, s.faces + s.n_vertices])))
    # a fin: a third triangle on an edge of the sphere
    f0 = s.faces[0]
    write_mesh(tmp_path / "fin.off", Mesh(np.vstack([s.vertices, [[0.0, 0.0, 3.0]]]),
                                         np.vstack([s.faces, [[f0[0], f0[1], s.n_vertices]]])))
    write_mesh(tmp_path / "loose.off", Mesh(np.vstack([s.vertices, [[5.0, 5.0, 5.0]]]), s.faces))
    args = [str(a) for a in make(tmp_path, pair)] + ["--out", str(tmp_path / "m.txt")]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 2, res.output
    assert message in res.output


def test_study_writes_tables_and_plots(pair, tmp_path):
    out = tmp_path / "study"
    code, text = run("study", pair[0].parent, "-k", "3..12", "--samples", 40,
                     "--out", out, "--json")
    assert code == 0, text
    obj = json.loads(text)
    assert obj["n_eig"] == list(range(3, 13))
    assert set(obj["summary"]) == {"hks", "wks"}
    for name in ("summary.csv", "per_pair.csv", "hit_rate.png", "cmc.png",
                 "eigenfunction_errors.png"):
        assert (out / name).stat().st_size > 0
    assert run("study", pair[0].parent, "-k", "2..5", "--out", out)[0] == 2
    old = CliRunner().invoke(main, ["study", str(pair[0].parent), "--n-eig", "2..5", "--out",
                                    str(out)])             # the deprecated spelling of -k
    assert old.exit_code == 2 and "deprecated" in old.stderr
