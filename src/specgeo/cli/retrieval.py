"""Commands on collections of shapes: ``index``, ``query``, ``retrieve``."""

from __future__ import annotations

import click

from ..errors import InputError
from ._app import _emit, main, require_finite, writes

METHODS = ("shapedna", "gps", "bow", "bofg")


def _execution(f):
    """``--workers`` / ``--scheduler`` and the TLS files of ``--scheduler``."""
    pem = click.Path(dir_okay=False, exists=True)
    f = click.option("--tls-config", type=pem, help="YAML file with ca-file, cert, key (or "
                     "a Dask config file with distributed.comm.tls)")(f)
    f = click.option("--tls-key", type=pem, help="client private key (PEM)")(f)
    f = click.option("--tls-cert", type=pem, help="client certificate (PEM)")(f)
    f = click.option("--tls-ca-file", type=pem, help="CA certificate of the scheduler (PEM)")(f)
    f = click.option("--scheduler", help="address of an existing Dask scheduler, e.g. "
                     "tls://HOST:8786 (never connect to a scheduler you do not trust)")(f)
    f = click.option("--workers", type=click.IntRange(1),
                     help="worker processes of a local Dask cluster (loopback, TLS; "
                          "default: serial)")(f)
    return f


def _security(workers, scheduler, tls):
    from ..retrieval.parallel import tls_security

    if workers and scheduler:
        raise click.UsageError("give --workers or --scheduler, not both")
    if any(tls.values()) and not scheduler:
        raise click.UsageError("--tls-* options are for --scheduler")
    return tls_security(tls["tls_ca_file"], tls["tls_cert"], tls["tls_key"], tls["tls_config"])


def _progress(as_json: bool):
    from ..retrieval.parallel import progress_bar

    return None if as_json else progress_bar()


@main.command()
@writes({"out": "folder"})
@click.argument("folder", type=click.Path())
@click.option("--out", type=click.Path(file_okay=False), required=True, help="index folder")
@click.option("--method", type=click.Choice(METHODS), default="shapedna", show_default=True)
@click.option("-k", "k", type=click.IntRange(2), default=100, show_default=True,
              help="eigenpairs per shape")
@_execution
@click.option("--json", "as_json", is_flag=True)
def index(folder, out, method, k, workers, scheduler, as_json, **tls):
    """Index the meshes of FOLDER (or of a list file): basis and descriptors once per shape,
    stored incrementally; running it again computes only what is missing."""
    from ..retrieval import build_index

    security = _security(workers, scheduler, tls)
    idx = build_index(folder, out, method=method, workers=workers, scheduler=scheduler,
                      progress=_progress(as_json), k=k, security=security)
    st = idx.stats
    result = {"index": str(out), "method": method, "n_shapes": len(idx.names),
              "computed": list(st["computed"]), "reused": list(st["reused"]),
              "failed": {str(n): str(e) for n, e in idx.failed.items()}}
    lines = [f"{out}: {len(idx.names)} shapes ({len(st['computed'])} computed, "
             f"{len(st['reused'])} reused, {len(idx.failed)} failed)"]
    lines += [f"  failed: {n}: {e}" for n, e in idx.failed.items()]
    _emit(result, as_json, "\n".join(lines))
    if not idx.names:   # exit status 2: nothing was indexed (no mesh found, or all failed)
        raise InputError(f"{folder}: nothing was indexed ({len(idx.failed)} failed)")


@main.command()
@click.argument("index_path", metavar="INDEX", type=click.Path(file_okay=False, exists=True))
@click.argument("mesh")
@click.option("--top", type=click.IntRange(1), default=10, show_default=True)
@click.option("--method", type=click.Choice(METHODS), help="default: the index's method")
@click.option("--json", "as_json", is_flag=True)
def query(index_path, mesh, top, method, as_json):
    """The TOP shapes of INDEX nearest to MESH (a mesh file or an indexed shape's name)."""
    from ..retrieval import query as run_query

    hits = run_query(index_path, mesh, top=top, method=method)
    _emit({"query": mesh, "results": hits}, as_json,
          "\n".join(f"{h['rank']:3d}  {h['distance']:.6g}  {h['name']}" for h in hits))


@main.command()
@writes({"index_path": "folder", "plot": "file"}, inputs=("labels",))
@click.argument("folder", type=click.Path(exists=True))
@click.option("--labels", type=click.Path(dir_okay=False, exists=True),
              help="CSV of name,label[,category]; default: the file-name prefix before the "
                   "last '_' or digit run")
@click.option("--method", type=click.Choice(METHODS), default="shapedna", show_default=True)
@click.option("--index", "index_path", type=click.Path(file_okay=False),
              help="keep the index there (default: a temporary folder)")
@click.option("-k", "k", type=click.IntRange(2), default=100, show_default=True)
@_execution
@click.option("--plot", type=click.Path(dir_okay=False), help="precision–recall PNG")
@click.option("--json", "as_json", is_flag=True)
def retrieve(folder, labels, method, index_path, k, workers, scheduler, plot, as_json, **tls):
    """Leave-one-out retrieval on FOLDER: NN, first/second tier, DCG, mAP, and a
    precision–recall plot."""
    from ..retrieval import retrieve as run_retrieve

    security = _security(workers, scheduler, tls)
    res = run_retrieve(folder, labels, method=method, plot=plot, index=index_path, workers=workers,
                       scheduler=scheduler, progress=_progress(as_json), k=k,
                       security=security)
    if not res["n_queries"]:
        raise InputError(f"{folder}: no class has two members, so leave-one-out retrieval "
                         "has no query to score (check --labels or the file names)")
    require_finite(**{k: res[k] for k in ("nn", "first_tier", "second_tier", "dcg", "map")})
    text = (f"{folder}: {len(res['names'])} shapes, {method}: NN {res['nn']:.3f}  "
            f"first tier {res['first_tier']:.3f}  second tier {res['second_tier']:.3f}  "
            f"DCG {res['dcg']:.3f}  mAP {res['map']:.3f}" + (f"\nwrote {plot}" if plot else ""))
    _emit(res, as_json, text)
