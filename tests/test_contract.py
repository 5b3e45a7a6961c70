"""The code contract of docs/contract.md, checked on every public signature.

Everything exported by ``specgeo`` and by its subpackages' ``__all__`` (the lazy PyTorch
exports of :mod:`specgeo.inverse` and the ``__all__`` of exported submodules included) is
introspected: banned parameter names, the
deprecation aliases that replace them, keyword-only options in the upper layers, numpydoc
``Parameters`` sections, typed errors, and the CLI's shared options.  The allow-lists below
are the work still to do (files another refactor owns); they may only shrink.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
import warnings
from pathlib import Path

import click
import numpy as np
import pytest

import specgeo
from specgeo import errors
from specgeo._deprecation import deprecated_signature

SRC = Path(specgeo.__file__).parent
SUBPACKAGES = ("mesh", "operators", "spectrum", "kernels", "distances", "descriptors",
               "correspondence", "retrieval", "processing", "inverse", "wavelets", "viz",
               "datasets")
UPPER = ("correspondence", "retrieval", "descriptors", "processing", "inverse", "viz")

#: spellings replaced by the contract's one name per concept (docs/contract.md §1)
BANNED = {
    "n_eig": "k", "n_eigs": "k", "neig": "k", "dims": "k_search", "refine_k": "k_refine",
    "k_final": "k", "k_source": "k", "random_state": "seed", "n_neighbours": "n_neighbors",
    "tau": "t / log_t / strength", "times": "t", "point_map": "pointmap",
    "source_to_target": "pointmap",
}
#: a banned spelling that names another concept there (documented in docs/contract.md)
BANNED_EXCEPTIONS = {
    ("specgeo.kernels.heat.optimal_diffusion_scale", "times"):
        "the candidate grid of the scale search, not the heat time",
    ("specgeo.processing.smoothing.diffusion_smoothing", "times"):
        "the candidate grid passed to optimal_diffusion_scale when t is None",
    ("specgeo.kernels.heat.ScaleCurve", "times"): "the scale search's grid (a result field)",
}
#: parameters with a default that may stay positional: sizes and optional data
POSITIONAL_DEFAULTS = {"k", "t", "bits", "path", "basis", "energies", "coefficients", "values",
                       "fields", "queries", "csv_path", "traces2", "labels", "weights", "bands",
                       "metric", "boundary", "targets", "samples", "thresholds", "fractions"}


def _exports():
    """{qualified name: object} of every public callable, first export wins."""
    found = {}
    for name in ("specgeo", "specgeo.filters", "specgeo.errors",
                 *(f"specgeo.{s}" for s in SUBPACKAGES),
                 # modules whose names the subpackage does not re-export
                 "specgeo.correspondence.registration", "specgeo.correspondence.study"):
        module = importlib.import_module(name)
        objs = [getattr(module, attr) for attr in getattr(module, "__all__", ())]
        # a submodule in __all__ (correspondence.evaluation, kernels.truncated) exports its own
        objs += [getattr(m, attr) for m in objs if inspect.ismodule(m)
                 for attr in getattr(m, "__all__", None) or
                 [a for a, o in vars(m).items() if not a.startswith("_")
                  and getattr(o, "__module__", None) == m.__name__]]
        for obj in objs:
            if inspect.ismodule(obj) or not callable(obj):
                continue
            found.setdefault(f"{obj.__module__}.{obj.__qualname__}", obj)
    return found


EXPORTS = _exports()


def _signature(obj):
    target = obj.__init__ if inspect.isclass(obj) and "__init__" in vars(obj) else obj
    try:
        return inspect.signature(target)
    except (TypeError, ValueError):       # builtins without a signature
        return None


def _functions():
    """(name, object, signature) of the callables that take user arguments (exception
    types excluded)."""
    for name, obj in sorted(EXPORTS.items()):
        if inspect.isclass(obj) and issubclass(obj, BaseException):
            continue
        sig = _signature(obj)
        if sig is not None:
            yield name, obj, sig


def test_the_export_walk_sees_every_layer():
    layers = {name.split(".")[1] for name in EXPORTS}
    assert set(UPPER) <= layers and {"mesh", "operators", "spectrum", "kernels"} <= layers
    assert len(EXPORTS) > 200
    assert "specgeo.inverse.localization.localize" in EXPORTS      # a lazy (torch) export


def test_no_banned_parameter_names():
    bad = [f"{name}({p}) → {BANNED[p]}" for name, _, sig in _functions()
           for p in sig.parameters if p in BANNED and (name, p) not in BANNED_EXCEPTIONS]
    assert not bad, "banned names (docs/contract.md §1):\n" + "\n".join(bad)


def test_deprecated_aliases_map_banned_names_onto_parameters():
    """Each alias is an old spelling that the signature no longer shows, onto a parameter
    it has; the renamed concepts of the contract all keep their old name for one release."""
    aliases = {}
    for name, obj, sig in _functions():
        wrapped = obj.__init__ if inspect.isclass(obj) else obj
        for old, new in getattr(wrapped, "__deprecated_aliases__", {}).items():
            assert old not in sig.parameters and new in sig.parameters, (name, old, new)
            aliases[name, old] = new
        for key in getattr(wrapped, "__deprecated_positional__", ()):
            assert sig.parameters[key].kind is inspect.Parameter.KEYWORD_ONLY, (name, key)
    expected = {
        ("specgeo.correspondence.refine.zoomout", "k_final"): "k",
        ("specgeo.correspondence.fmap.fit_functional_map", "k_source"): "k",
        ("specgeo.correspondence.fmap.FunctionalMapEnergy", "k_source"): "k",
        ("specgeo.correspondence.study.run_study", "n_eig"): "k",
        ("specgeo.correspondence.tensor_matching.match_features", "n_neighbours"): "n_neighbors",
        ("specgeo.correspondence.tensor_matching.build_tensor", "n_neighbours"): "n_neighbors",
        ("specgeo.correspondence.study.pair_scores", "n_eig"): "k",
        ("specgeo.processing.symmetry.intrinsic_symmetry", "dims"): "k_search",
        ("specgeo.processing.symmetry.intrinsic_symmetry", "refine_k"): "k_refine",
        ("specgeo.processing.symmetry.intrinsic_symmetry", "random_state"): "seed",
        ("specgeo.processing.fiedler.segment", "random_state"): "seed",
        ("specgeo.descriptors.feature_distances.pairwise", "k"): "n_neighbors",
        ("specgeo.descriptors.feature_distances.hks_distance", "k"): "n_neighbors",
        ("specgeo.descriptors.feature_distances.hks_distance", "times"): "t",
        ("specgeo.descriptors.feature_distances.wks_distance", "k"): "n_neighbors",
        ("specgeo.descriptors.hks.hks", "times"): "t",
        ("specgeo.descriptors.hks.heat_trace", "times"): "t",
        ("specgeo.descriptors.hks.hks_times", "n"): "n_times",
        ("specgeo.descriptors.wks.wks_energies", "n"): "n_energies",
        ("specgeo.descriptors.heat_maps.heat_kernel_map", "times"): "t",
        ("specgeo.descriptors.si_hks.si_hks", "tau"): "log_t",
        ("specgeo.inverse.localization.localize", "tau"): "strength",
        ("specgeo.viz.render.render_map", "source_to_target"): "pointmap",
        ("specgeo.viz.render.transferred_colors", "source_to_target"): "pointmap",
        ("specgeo.viz.compare.render_map_transfer", "point_map"): "pointmap",
        ("specgeo.viz.compare.render_map_transfer", "source"): "source_mesh",
        ("specgeo.viz.compare.render_map_transfer", "target"): "target_mesh",
    }
    assert expected.items() <= aliases.items()


def test_upper_layer_options_are_keyword_only():
    """After the data, only sizes (k, k_*, n_*, bits) and optional data (docs/contract.md
    §5) may be positional; result dataclasses are exempt (their fields are the data)."""
    bad = []
    for name, obj, sig in _functions():
        if name.split(".")[1] not in UPPER:
            continue
        if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
            continue
        bad += [f"{name}({p.name})" for p in sig.parameters.values()
                if p.kind is p.POSITIONAL_OR_KEYWORD and p.default is not p.empty
                and p.name not in POSITIONAL_DEFAULTS
                and not re.fullmatch(r"(k|n)_\w+", p.name)]
    assert not bad, "positional options:\n" + "\n".join(bad)


def test_mass_is_a_kind_string_wherever_it_is_an_option():
    from specgeo.operators import MASS_KINDS

    for name, _, sig in _functions():
        p = sig.parameters.get("mass")
        if p is not None and p.default is not p.empty:
            assert p.default in MASS_KINDS, (name, p.default)


def test_old_spellings_still_work_and_warn():
    from specgeo.datasets import icosphere
    from specgeo.descriptors import hks, pairwise
    from specgeo.spectrum import eigenbasis
    from specgeo.operators import cotan_laplacian

    basis = eigenbasis(cotan_laplacian(icosphere(1)), 10, method="dense")
    t = np.array([0.1, 1.0])
    with pytest.warns(DeprecationWarning, match="'times' is deprecated, use 't'"):
        old = hks(basis, times=t)
    np.testing.assert_array_equal(old, hks(basis, t))
    X = np.random.default_rng(0).normal(size=(5, 3))
    with pytest.warns(DeprecationWarning, match="'k' is deprecated, use 'n_neighbors'"):
        idx, _ = pairwise(X, X, k=1)
    np.testing.assert_array_equal(idx[:, 0], np.arange(5))
    with pytest.warns(DeprecationWarning, match="by position"):
        by_position = hks(basis, t, 100, True)           # n_times, scaled used to be positional
    np.testing.assert_array_equal(by_position, hks(basis, t, scaled=True))

    from specgeo.processing import laplacian_smoothing

    sphere = icosphere(1)
    with pytest.warns(DeprecationWarning, match="alpha, iterations by position"):
        old_smooth = laplacian_smoothing(sphere, 0.3, 2)
    np.testing.assert_array_equal(old_smooth.vertices,
                                  laplacian_smoothing(sphere, alpha=0.3, iterations=2).vertices)


def test_the_deprecation_helper():
    @deprecated_signature(renamed={"old": "new"}, keyword_only=("b", "c"))
    def f(a, *, new=1, b=2, c=3):
        return a, new, b, c

    assert list(inspect.signature(f).parameters) == ["a", "new", "b", "c"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert f(0, new=5, b=6) == (0, 5, 6, 3)             # the new spelling is silent
    with pytest.warns(DeprecationWarning):
        assert f(0, old=5) == (0, 5, 2, 3)
    with pytest.warns(DeprecationWarning):
        assert f(0, 7, 8) == (0, 1, 7, 8)
    with pytest.raises(TypeError, match="both"):
        f(0, old=1, new=2)
    with pytest.raises(TypeError, match="multiple values"):
        f(0, 7, b=8)
    with pytest.raises(TypeError, match="at most 3"):
        f(0, 1, 2, 3)
    with pytest.raises(AssertionError):
        deprecated_signature(renamed={"x": "missing"})(f)


# ------------------------------------------------------------------ docstrings
def test_every_public_callable_has_a_docstring():
    missing = [name for name, obj in EXPORTS.items() if not inspect.getdoc(obj)]
    assert not missing, missing


def test_numpydoc_parameters_everywhere():
    """Every public callable that takes arguments has a numpydoc ``Parameters`` section (an
    ``Attributes`` section for result dataclasses and named tuples)."""
    bad = []
    for name, obj, sig in _functions():
        record = dataclasses.is_dataclass(obj) or (inspect.isclass(obj) and issubclass(obj, tuple)
                                                    and hasattr(obj, "_fields"))
        section = "Attributes|Parameters" if record else "Parameters"
        takes = [p for p in sig.parameters if p not in ("self", "cls")]
        if takes and not re.search(rf"^({section})\n-{{10}}", inspect.getdoc(obj) or "", re.M):
            bad.append(name)
    assert not bad, "no numpydoc Parameters section:\n" + "\n".join(bad)


# ------------------------------------------------------------------ errors
#: bare ``raise ValueError(`` left in the upper layers (file: count); none is left, and a
#: new one fails this test
BARE_VALUE_ERRORS: dict[str, int] = {}


def test_upper_layers_raise_typed_errors():
    counts = {}
    for layer in (*UPPER, "cli"):
        for path in sorted((SRC / layer).glob("*.py")):
            n = len(re.findall(r"raise ValueError\(", path.read_text()))
            if n:
                counts[f"{layer}/{path.name}"] = n
    over = {f: n for f, n in counts.items() if n > BARE_VALUE_ERRORS.get(f, 0)}
    assert not over, f"bare ValueErrors (use specgeo.errors): {over}"
    assert all(counts.get(f, 0) <= n for f, n in BARE_VALUE_ERRORS.items())


def test_error_types_keep_the_builtin_bases():
    assert issubclass(errors.InputError, ValueError)
    assert issubclass(errors.SpectrumError, ValueError)
    e = errors.IndexRangeError("vertex 10 is out of range [0, 5)")
    assert isinstance(e, IndexError) and isinstance(e, ValueError)
    assert isinstance(e, errors.SpecgeoError)


def test_typed_errors_from_the_upper_layers():
    from specgeo.correspondence import PointMap
    from specgeo.descriptors import hks_times, pairwise
    from specgeo.viz import map_indices

    with pytest.raises(errors.IndexRangeError):
        PointMap([0, 7], 3)
    with pytest.raises(errors.SpectrumError):
        hks_times(np.zeros(3))
    with pytest.raises(errors.InputError):
        pairwise(np.ones((2, 3)), np.ones((2, 2)))
    with pytest.raises(errors.InputError):
        map_indices(np.array([0, 5]), 2, 3)

    from specgeo.correspondence.geodesic_sampling import farthest_points
    from specgeo.datasets import icosphere
    from specgeo.processing import laplacian_smoothing

    sphere = icosphere(1)
    with pytest.raises(errors.IndexRangeError):
        farthest_points(sphere, 3, seeds=[sphere.n_vertices])
    with pytest.raises(errors.InputError, match="alpha"):
        laplacian_smoothing(sphere, alpha=2.0)


# ------------------------------------------------------------------ CLI
def _commands():
    from specgeo.cli import main

    return main.commands


#: commands that compute an eigenbasis (through specgeo.spectrum.eigenbasis)
EIGENBASIS_COMMANDS = ("spectrum", "descriptors", "heat", "distance", "match", "study",
                       "render", "filter")


def test_cli_k_is_the_eigenpair_option_everywhere():
    for name, cmd in _commands().items():
        for p in cmd.params:
            if isinstance(p, click.Option) and not p.hidden:
                assert not {"--n-eig", "--n-eigs", "--dims"} & set(p.opts), (name, p.opts)
                if p.name == "k":
                    assert "-k" in p.opts, (name, p.opts)


def test_cli_cache_wherever_an_eigenbasis_is_computed():
    cmds = _commands()
    for name in EIGENBASIS_COMMANDS:
        assert "cache" in {p.name for p in cmds[name].params}, name


def test_cli_render_is_always_a_file():
    for name, cmd in _commands().items():
        for p in cmd.params:
            if p.name == "render":
                assert "folder" not in (p.help or ""), name
                assert getattr(p.type, "file_okay", True), name


def test_cli_exits_2_on_an_upper_layer_user_error(tmp_path):
    """A descriptor option out of range is an InputError from specgeo.descriptors, which
    the CLI reports as a user error (exit 2), not as an internal one (exit 1)."""
    from click.testing import CliRunner

    from specgeo.cli import main
    from specgeo.datasets import icosphere
    from specgeo.mesh import write_mesh

    write_mesh(tmp_path / "s.off", icosphere(1))
    res = CliRunner().invoke(main, ["descriptors", str(tmp_path / "s.off"), "--kind", "si-hks",
                                    "-k", "10", "--scales", "10000", "--out",
                                    str(tmp_path / "d.npy")])
    assert res.exit_code == 2, res.output
    assert "n_freq" in res.stderr and "internal error" not in res.stderr
