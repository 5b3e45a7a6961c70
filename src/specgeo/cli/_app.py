"""The ``specgeo`` command group and what its commands share: error handling (user errors
exit 2, internal errors exit 1, one line each), progress on stderr, valid JSON output, the
pre-flight check of output files, the operator options."""

from __future__ import annotations

import functools
import json
import math
import os
import signal
import sys
import threading
import time
import traceback
from pathlib import Path

import click
import numpy as np

from ..errors import SpecgeoError
from ..io_safety import check_output

LAPLACIANS = ("cotan", "intrinsic", "graph", "robust", "pointcloud")
MASSES = ("lumped", "voronoi", "fem", "average")
#: environment variable that turns on ``--debug``
DEBUG_ENV = "SPECGEO_DEBUG"


def _debugging(ctx) -> bool:
    return bool(ctx.params.get("debug")) or os.environ.get(DEBUG_ENV, "") not in ("", "0")


def _terminate(signum, frame):  # SIGTERM → SystemExit: ``finally`` blocks remove temp files
    raise SystemExit(128 + signum)


class _Group(click.Group):
    """Exit statuses of every command:

    * 0 — success;
    * 2 — a user error: bad input (:class:`~specgeo.errors.SpecgeoError`), a file that
      cannot be read or written (``OSError``), a usage error (click): one line on stderr;
    * 1 — an internal error (anything else: a bug, ``MemoryError``, a solver that fails
      unexpectedly): one line saying so; ``--debug`` or ``SPECGEO_DEBUG=1`` adds the
      traceback.
    """

    def invoke(self, ctx):
        main_thread = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
        try:
            return super().invoke(ctx)
        except (click.exceptions.ClickException, click.exceptions.Exit,
                click.exceptions.Abort):
            raise
        except (SpecgeoError, OSError) as exc:
            if _debugging(ctx):
                traceback.print_exc()
            click.echo(f"specgeo: error: {_one_line(exc)}", err=True)
            ctx.exit(2)
        except Exception as exc:  # noqa: BLE001 - the last line of defence
            if _debugging(ctx):
                traceback.print_exc()
                hint = ""
            else:
                hint = f" (run with --debug or {DEBUG_ENV}=1 for the traceback)"
            click.echo(f"specgeo: internal error: {type(exc).__name__}: {_one_line(exc)}"
                       f"{hint}", err=True)
            ctx.exit(1)
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)


def _one_line(exc) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="specgeo")
@click.option("--debug", is_flag=True,
              help=f"print the traceback of an error (also: {DEBUG_ENV}=1)")
def main(debug):
    """Spectral geometry processing: meshes → Laplace–Beltrami spectra → shape analysis."""


# ------------------------------------------------------------------ JSON
def _finite(obj, path: str, found: dict):
    """``obj`` with numpy scalars/arrays as Python values and non-finite floats as None;
    ``found[path without indices]`` collects what was replaced."""
    if isinstance(obj, dict):
        return {k: _finite(v, f"{path}.{k}" if path else str(k), found) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_finite(v, path, found) for v in obj]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if math.isfinite(x):
            return x
        found.setdefault(path, []).append(repr(x))
        return None
    return obj


def to_json(obj, reasons: dict | None = None) -> str:
    """Strict JSON (RFC 8259: no NaN or Infinity tokens) of a command's result.

    Every non-finite number becomes ``null``, and ``null_reasons`` maps the key that held it
    (dotted path, list indices dropped) to why: ``reasons[key]`` when the command knows,
    else ``"not a finite number (inf)"`` with the count for lists."""
    found: dict = {}
    clean = _finite(obj, "", found)
    if found:
        why = {}
        for key, values in found.items():
            kinds = ", ".join(sorted(set(values)))
            count = f"{len(values)} values " if len(values) > 1 else ""
            why[key] = (reasons or {}).get(key, f"{count}not a finite number ({kinds}): "
                                                 "overflow, or undefined for this input")
        clean["null_reasons"] = why
    return json.dumps(clean, indent=2, allow_nan=False)


def _emit(obj, as_json: bool, text: str, reasons: dict | None = None):
    click.echo(to_json(obj, reasons) if as_json else text)


def require_finite(**metrics) -> None:
    """Raise :class:`~specgeo.errors.MetricError` if an error metric is not finite: a
    NaN or infinite error is a failure, never a result."""
    from ..errors import MetricError

    bad = {k: v for k, v in metrics.items() if not np.all(np.isfinite(v))}
    if bad:
        raise MetricError("non-finite " + ", ".join(
            f"{k} = {float(np.asarray(v, dtype=float).ravel()[0])}" for k, v in bad.items())
            + " (degenerate input: a zero-size or disconnected shape?)")


# ------------------------------------------------------------------ outputs
def writes(outputs: dict, inputs=()):
    """Decorator of a command that writes files: adds ``--force`` and checks, *before* the
    command runs, every output (:func:`specgeo.io_safety.check_output`).

    ``outputs`` maps option names to ``"file"``, ``"folder"``, ``"render"`` (a picture
    file, or the deprecated folder form of :func:`render_path`) or a suffix the command
    appends when missing (``".npy"``); ``inputs`` names the options holding input files,
    which an output may not replace without ``--force``."""
    def deco(command):
        @functools.wraps(command)
        def wrapper(*args, force=False, **kw):
            ins = [kw.get(i) for i in inputs]
            for name, kind in outputs.items():
                if kw.get(name) is None:
                    continue
                target = str(kw[name])
                if kind.startswith(".") and not target.endswith(kind):
                    target += kind
                folder = kind == "folder" or (kind == "render" and _folder_form(target))
                check_output(target, ins, force=force, folder=folder)
            return command(*args, **kw)
        return click.option("--force", is_flag=True,
                            help="allow an output to replace an input file")(wrapper)
    return deco


def _folder_form(path) -> bool:
    """A ``--render`` value in the deprecated folder form: an existing folder or a name
    without a suffix."""
    p = Path(path)
    return p.is_dir() or not p.suffix


def render_path(render, default_name: str) -> Path:
    """The picture file of a ``--render`` option, which is a file for every command.

    The folder form that ``match --render`` took before (an existing folder or a name
    without a suffix) still works for one release: the picture is ``default_name`` inside
    it, and a deprecation line goes to stderr."""
    if not _folder_form(render):
        return Path(render)
    click.echo(f"specgeo: warning: --render {render} is a folder; this form is deprecated, "
               "give the picture file (e.g. --render map.png)", err=True)
    return Path(render) / default_name


class _Progress:
    """Progress of a long step on stderr: a ticking timer on a terminal, else start/end lines."""

    def __init__(self, label: str, enabled: bool):
        self.label, self.verbose = label, enabled
        self.enabled = enabled and sys.stderr.isatty()
        self._stop = threading.Event()

    def __enter__(self):
        self.t0 = time.perf_counter()
        if self.enabled:
            threading.Thread(target=self._tick, daemon=True).start()
        elif self.verbose:
            click.echo(f"{self.label} …", err=True)
        return self

    def _tick(self):
        while not self._stop.wait(0.5):
            click.echo(f"\r{self.label} … {time.perf_counter() - self.t0:5.1f} s", err=True,
                       nl=False)

    def __exit__(self, *exc):
        self._stop.set()
        if self.verbose:
            click.echo(f"\r{self.label} done in {time.perf_counter() - self.t0:.2f} s", err=True)


def build_operator(shape, laplacian: str, mass: str, boundary: str):
    """The operator selected by the CLI options for a loaded shape."""
    from ..mesh import Mesh, PointCloud, TetMesh
    from .. import operators as ops

    if isinstance(shape, TetMesh):
        return ops.tet_laplacian(shape, mass="lumped" if mass == "lumped" else "fem",
                                 boundary=boundary)
    if laplacian == "pointcloud" or isinstance(shape, PointCloud):
        return ops.pointcloud_laplacian(shape.vertices)
    assert isinstance(shape, Mesh)
    if laplacian == "graph":
        return ops.graph_laplacian(shape)
    if laplacian == "robust":
        return ops.robust_mesh_laplacian(shape)
    return ops.cotan_laplacian(shape, mass=mass, boundary=boundary,
                               intrinsic=laplacian == "intrinsic")


def cache_option(f):
    """``--cache FOLDER``: the eigenbasis cache of every command that computes an eigenbasis
    (:func:`specgeo.spectrum.eigenbasis`, ``cache=``)."""
    return click.option("--cache", type=click.Path(file_okay=False),
                        help="eigenbasis cache folder")(f)


def _operator_options(f):
    f = click.option("--boundary", type=click.Choice(["neumann", "dirichlet"]),
                     default="neumann", show_default=True)(f)
    f = click.option("--mass", type=click.Choice(MASSES), default="fem", show_default=True,
                     help="mass matrix of the cotangent Laplacian")(f)
    f = click.option("--laplacian", type=click.Choice(LAPLACIANS), default="cotan",
                     show_default=True,
                     help="intrinsic: the cotangent Laplacian of the intrinsic Delaunay "
                          "triangulation (for obtuse, remeshed triangulations)")(f)
    return f
