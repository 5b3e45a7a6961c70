"""``--cache DIR`` on every command that computes an eigenbasis: the first run stores the
basis, a second run reads it back and writes the same output."""

import numpy as np
import pytest
from click.testing import CliRunner

from specgeo.cli import main
from specgeo.datasets import icosphere, tube_poses
from specgeo.mesh import read_mesh, write_mesh


@pytest.fixture(scope="module")
def shapes(tmp_path_factory):
    d = tmp_path_factory.mktemp("cache")
    write_mesh(d / "sphere.off", icosphere(2))
    for i, m in enumerate(tube_poses(2, count=10)):
        write_mesh(d / f"tube_{i}.off", m)
    return d


def run(*args):
    res = CliRunner().invoke(main, [str(a) for a in args])
    assert res.exit_code == 0, res.output
    return res


COMMANDS = {
    "heat": lambda d, out: ("heat", d / "sphere.off", "--source", 3, "--t", 1.0, "--method",
                            "truncated", "-k", 20, "--out", out),
    "distance": lambda d, out: ("distance", d / "sphere.off", "--source", 3, "--kind",
                                "biharmonic", "-k", 20, "--out", out),
    "render": lambda d, out: ("render", d / "sphere.off", "--eigenfunction", 4, "--out", out),
    "filter": lambda d, out: ("filter", d / "sphere.off", "--lowpass", 10, "--out", out),
    "match": lambda d, out: ("match", d / "tube_0.off", d / "tube_1.off", "-k", 20,
                             "--k-init", 8, "--out", out),
}
SUFFIX = {"heat": ".npy", "distance": ".npy", "render": ".png", "filter": ".off",
          "match": ".txt"}


def _read(path):
    if path.suffix == ".npy":
        return np.load(path)
    if path.suffix == ".off":
        return read_mesh(path).vertices
    if path.suffix == ".txt":
        return np.loadtxt(path)
    return path.stat().st_size > 0


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_a_second_run_reads_the_cached_basis(shapes, tmp_path, name):
    cache = tmp_path / "cache"
    first, second = (tmp_path / f"{i}{SUFFIX[name]}" for i in (1, 2))
    run(*COMMANDS[name](shapes, first), "--cache", cache)
    entries = sorted(p.name for p in cache.iterdir())
    assert entries, f"{name}: nothing cached"
    stamps = {p.name: p.stat().st_mtime_ns for p in cache.iterdir()}
    run(*COMMANDS[name](shapes, second), "--cache", cache)
    assert sorted(p.name for p in cache.iterdir()) == entries        # read, not re-stored
    assert {p.name: p.stat().st_mtime_ns for p in cache.iterdir()} == stamps
    np.testing.assert_array_equal(_read(first), _read(second))
