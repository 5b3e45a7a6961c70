"""The on-disk index: build, resume after an interruption, bad meshes, queries, retrieve()."""

import hashlib
import json
import os

import numpy as np
import pytest

from specgeo.datasets.collection import write_collection
from specgeo.retrieval import build_index, query, retrieve
from specgeo.retrieval.collection import Index, list_meshes

SMALL = dict(classes=("capsule", "square"), poses=2, levels=(2,), h=0.15)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    f = tmp_path_factory.mktemp("coll")
    write_collection(f, "small", **SMALL)              # 2 classes × (2 poses + 5 copies)
    return f


@pytest.fixture(scope="module")
def index(folder, tmp_path_factory):
    return build_index(folder, tmp_path_factory.mktemp("idx"), method="shapedna", k=20)


def _records(idx):
    return {n: idx.record(n).basis.eigenvalues for n in idx.names}


def test_build_and_distance_matrix(index, folder):
    assert len(index.names) == 14 and not index.failed
    assert sorted(index.stats["computed"]) == index.names and not index.stats["reused"]
    D = index.distance_matrix()
    assert D.shape == (14, 14)
    np.testing.assert_allclose(D, D.T, rtol=0, atol=0)
    assert np.all(np.diag(D) == 0)
    # shape files are self-describing: the SHA-256 of the mesh file they came from
    meta = index.record(index.names[0]).meta
    assert meta["sha256"] == hashlib.sha256((folder / index.names[0]).read_bytes()).hexdigest()


def test_resume_recomputes_only_what_is_missing(folder, index, tmp_path):
    out = tmp_path / "idx"

    def interrupt(done, total, name):
        if done == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_index(folder, out, k=20, progress=interrupt)
    done = sorted(p.name for p in (out / "shapes").glob("*.npz"))
    assert len(done) == 5 and not list((out / "shapes").glob(".*"))  # atomic: no temp left
    mtimes = {p: os.stat(out / "shapes" / p).st_mtime_ns for p in done}
    again = build_index(folder, out, k=20)
    assert len(again.stats["reused"]) == 5 and len(again.stats["computed"]) == 9
    assert {p: os.stat(out / "shapes" / p).st_mtime_ns for p in done} == mtimes
    # and the result is the uninterrupted one, bit for bit (same deterministic solver)
    ref, got = _records(index), _records(again)
    assert ref.keys() == got.keys()
    for n in ref:
        np.testing.assert_array_equal(got[n], ref[n])
    # a third run computes nothing; changing k recomputes everything
    assert build_index(folder, out, k=20).stats["computed"] == []
    assert len(build_index(folder, out, k=12).stats["computed"]) == 14


def test_bad_and_changed_meshes(folder, tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    names = sorted(p.name for p in folder.glob("capsule_*.off"))[:3]
    for n in names:
        (src / n).write_bytes((folder / n).read_bytes())
    (src / "broken_1.off").write_text("OFF\n3 1 0\n0 0 0\n1 0\n")
    (src / "empty_1.off").write_text("")
    idx = build_index(src, tmp_path / "idx", k=12)
    assert sorted(idx.names) == names
    assert set(idx.failed) == {"broken_1.off", "empty_1.off"}
    assert "line" in idx.failed["broken_1.off"] and "empty" in idx.failed["empty_1.off"]
    # a modified mesh file is recomputed, the others are reused
    (src / names[0]).write_bytes((folder / "square_null0-0.off").read_bytes())
    again = build_index(src, tmp_path / "idx", k=12)
    assert again.stats["computed"] == [names[0]] and len(again.stats["reused"]) == 2


def test_queries(index, folder):
    name = index.names[3]
    by_name = query(index.path, name, top=3)
    assert len(by_name) == 3 and name not in [a["name"] for a in by_name]
    D = index.distance_matrix()
    row = np.delete(D[3], 3)
    assert [a["distance"] for a in by_name] == pytest.approx(np.sort(row)[:3], rel=1e-12)
    # a mesh file: recomputed with the index parameters, it finds itself at distance 0
    by_file = query(index.path, folder / name, top=2)
    assert by_file[0]["name"] == name and by_file[0]["distance"] <= 1e-9 * D.max()
    with pytest.raises(FileNotFoundError):
        query(index.path, folder / "nope.off")


@pytest.mark.parametrize("method, params", [("gps", {"n_samples": 200}),
                                            ("bow", {"size": 8}),
                                            ("bow", {"size": 8, "descriptor": "hks", "bits": 64}),
                                            ("bow", {"size": 6, "spatial": True}),
                                            ("bofg", {"size": 4})])
def test_methods_fit_and_transform_agree(index, folder, method, params):
    """A query by file goes through transform() with the stored vocabulary; its distances
    must reproduce the row of the fitted distance matrix (same record, same state)."""
    D = index.distance_matrix(method, params)
    assert D.shape == (14, 14) and np.isfinite(D).all() and (D >= 0).all()
    i = 5
    ans = index.query(folder / index.names[i], top=14, method=method, params=params)
    got = {a["name"]: a["distance"] for a in ans}
    for j, n in enumerate(index.names):
        assert got[n] == pytest.approx(D[i, j], rel=1e-9, abs=1e-12 * D.max())


def test_retrieve_json(folder, tmp_path):
    out = retrieve(folder, labels=folder / "labels.csv", method="shapedna",
                   plot=tmp_path / "pr.png", k=20)
    for key in ("nn", "first_tier", "second_tier", "dcg", "map", "distance_matrix"):
        assert key in out
    json.dumps(out)
    assert len(out["distance_matrix"]) == 14 and set(out["labels"]) == {"capsule", "square"}
    assert set(out["categories"]) == {"null", "isometry", "scale", "noise", "holes",
                                      "resampling", "topology"}
    assert out["nn"] == 1.0                       # two very different classes
    assert (tmp_path / "pr.png").read_bytes()[:4] == b"\x89PNG"


def test_list_file_and_errors(folder, tmp_path):
    lst = tmp_path / "list.txt"
    lst.write_text(f"# two shapes\n{folder / 'capsule_null0-0.off'}\n"
                   f"{folder / 'square_null0-0.off'}  # absolute paths\n")
    assert [n for n, _ in list_meshes(lst)] == [str(folder / "capsule_null0-0.off"),
                                                str(folder / "square_null0-0.off")]
    idx = build_index(lst, tmp_path / "i", method="shapedna", k=8)
    assert len(idx.names) == 2
    with pytest.raises(ValueError, match="method"):
        build_index(lst, tmp_path / "i", method="fourier")
    with pytest.raises(ValueError, match="unknown shapedna parameter"):
        idx.distance_matrix("shapedna", {"kk": 3})
    with pytest.raises(FileNotFoundError):
        Index(tmp_path)
