"""Running per-shape work serially or on a Dask cluster (``dask.distributed``).

:func:`run` maps a function over tasks and yields ``(key, result)`` as tasks finish:

* ``workers=None, scheduler=None`` — serially in this process;
* ``workers=N`` — on a ``LocalCluster`` of N single-threaded worker processes, started and
  closed here, bound to loopback (127.0.0.1) and secured: mutual TLS with a throw-away
  certificate made for this run (``Security.temporary()``), so no other process of the
  machine can connect to it and submit work; its HTTP servers (scheduler on an ephemeral
  loopback port — never the well-known 8787 —, workers) are stopped as soon as the cluster
  is up, unless ``dashboard=True``;
* ``scheduler="tls://HOST:PORT"`` — on an existing cluster (``dask scheduler`` plus
  ``dask worker`` processes on any machines that can import specgeo), with
  ``security`` = :func:`tls_security` (CA, certificate and key files, or the
  ``distributed.comm.tls`` settings of a Dask config file).  A plain ``tcp://`` scheduler
  is accepted with a warning unless it is on loopback.

**Never connect to a scheduler you do not trust**: a Dask scheduler sends the client
pickled results, and unpickling runs code — whoever runs the scheduler can run code as you.
TLS authenticates both ends; it does not make an untrusted scheduler safe.

Failure tolerance: a task whose function raises is retried ``retries`` times, then yielded
with the exception as its result; a worker that dies (killed, out of memory) loses nothing —
the scheduler reruns its tasks on the other workers (up to
``distributed.scheduler.allowed-failures`` deaths per task, then the task is yielded with
``KilledWorker``).  The function runs with one BLAS thread on every path (no
oversubscription, and the serial result up to rounding: measured ≤ 3e-15 relative between
processes of one machine).
"""

from __future__ import annotations

import sys
import uuid
import warnings
from pathlib import Path
from collections.abc import Callable, Iterable, Iterator

from threadpoolctl import threadpool_limits

from ..errors import InputError, MissingDependencyError, SpecgeoWarning


def require_distributed() -> None:
    """Raise :class:`~specgeo.errors.MissingDependencyError` unless Dask's ``distributed`` is
    installed (the ``distributed`` extra); serial runs never need it."""
    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        raise MissingDependencyError("parallel runs (workers or a scheduler) need Dask: "
                                     "pip install 'specgeo[distributed]'") from exc


def single_threaded(fn: Callable, *args):
    """``fn(*args)`` with one BLAS/OpenMP thread (determinism, and no oversubscription)."""
    with threadpool_limits(1):
        return fn(*args)


def tls_security(ca_file=None, cert=None, key=None, config=None):
    """A ``distributed.security.Security`` for a TLS scheduler.

    Parameters
    ----------
    ca_file, cert, key : the certificate authority that signed the scheduler's certificate,
        and this client's certificate and private key (PEM files; ``key`` may be omitted
        when ``cert`` holds both).
    config : a YAML file of the same three paths (keys ``ca-file``, ``cert``, ``key``) or a
        Dask config file (``distributed: comm: tls: {ca-file, client: {cert, key}}``);
        explicit arguments win.

    Returns
    -------
    Security requiring encryption, or None when nothing is given.

    Raises
    ------
    InputError
        When a file is missing or the config file cannot be read.
    """
    require_distributed()
    import yaml
    from distributed.security import Security

    if config is not None:
        try:
            conf = yaml.safe_load(Path(config).read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise InputError(f"{config}: cannot read the TLS config ({exc})") from None
        tls = conf.get("distributed", {}).get("comm", {}).get("tls", conf)
        client = tls.get("client", {}) if isinstance(tls.get("client"), dict) else {}
        ca_file = ca_file or tls.get("ca-file")
        cert = cert or tls.get("cert") or client.get("cert")
        key = key or tls.get("key") or client.get("key")
    if not (ca_file or cert or key):
        return None
    for name, path in (("CA file", ca_file), ("certificate", cert), ("key", key)):
        if path is not None and not Path(path).is_file():
            raise InputError(f"{path}: TLS {name} not found")
    if not (ca_file and cert):
        raise InputError("TLS needs at least a CA file and a client certificate")
    return Security(tls_ca_file=str(ca_file), tls_client_cert=str(cert),
                    tls_client_key=None if key is None else str(key),
                    require_encryption=True)


def run(fn: Callable, tasks: Iterable[tuple[str, tuple]], *, workers: int | None = None,
        scheduler: str | None = None, retries: int = 2,
        progress: Callable | None = None, security=None,
        dashboard: bool = False) -> Iterator[tuple[str, object]]:
    """Yield ``(key, fn(*args))`` for every ``(key, args)`` of ``tasks``, in completion order;
    a failed task yields its exception instead of a result (serially the first exception of
    the call, with no retry: a deterministic function fails the same way again).

    ``progress(done, total, key)`` is called after the caller has handled each result.
    ``security`` (:func:`tls_security`) is for ``scheduler``; ``dashboard`` keeps the
    local cluster's dashboard (on an ephemeral loopback port) instead of stopping it."""
    tasks = list(tasks)
    if workers is not None and scheduler is not None:
        raise InputError("give either workers (a local cluster) or scheduler (an existing one)")
    if workers is not None and (int(workers) != workers or workers < 1):
        raise InputError(f"workers must be a positive integer, got {workers}")
    if int(retries) != retries or retries < 0:
        raise InputError(f"retries must be a non-negative integer, got {retries}")
    results = (_serial(fn, tasks) if (workers is None and scheduler is None) or not tasks
               else _dask(fn, tasks, workers, scheduler, int(retries), security, dashboard))
    for done, (key, res) in enumerate(results, start=1):
        yield key, res
        if progress is not None:  # after the caller has handled (e.g. stored) the result
            progress(done, len(tasks), key)


def _serial(fn, tasks):
    for key, args in tasks:
        try:
            res = single_threaded(fn, *args)
        except Exception as exc:  # noqa: BLE001 - reported per task, never aborts the rest
            res = exc
        yield key, res


def _stop_http(dask_scheduler=None, dask_worker=None):
    server = getattr(dask_scheduler or dask_worker, "http_server", None)
    if server is not None:
        server.stop()
    return server is not None


def local_cluster(workers: int, dashboard: bool = False):
    """A ``LocalCluster`` of ``workers`` single-threaded processes on loopback, with mutual
    TLS (a temporary certificate) and, unless ``dashboard``, no HTTP server left open."""
    require_distributed()
    from distributed import LocalCluster
    from distributed.security import Security

    return LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                        host="127.0.0.1", protocol="tls", security=Security.temporary(),
                        dashboard_address="127.0.0.1:0",
                        scheduler_kwargs={"dashboard": bool(dashboard)},
                        worker_dashboard_address="127.0.0.1:0")


def _open_client(workers, scheduler, security, dashboard):
    from distributed import Client

    if scheduler is None:
        cluster = local_cluster(workers, dashboard)
        client = Client(cluster)
        if not dashboard:
            client.run_on_scheduler(_stop_http)
            client.run(_stop_http)
        return client, cluster
    if str(scheduler).startswith("tls://") and security is None:
        from distributed.security import Security

        security = Security()                     # distributed.comm.tls of the Dask config
        if not (security.tls_ca_file and security.tls_client_cert):
            raise InputError(f"{scheduler} needs TLS certificates: a CA file and a client "
                             "certificate (--tls-ca-file, --tls-cert, --tls-key, --tls-config)")
    elif security is None:
        host = str(scheduler).split("://")[-1].rsplit(":", 1)[0]
        if host not in ("127.0.0.1", "localhost", "[::1]"):
            warnings.warn(f"connecting to {scheduler} without TLS: the traffic is neither "
                          "encrypted nor authenticated (use tls:// with certificates, and "
                          "never connect to a scheduler you do not trust)", SpecgeoWarning,
                          stacklevel=4)
    return Client(scheduler, timeout="20s", security=security), None


def _dask(fn, tasks, workers, scheduler, retries, security=None, dashboard=False):
    require_distributed()
    from distributed import as_completed

    client, cluster = _open_client(workers, scheduler, security, dashboard)
    names, futures = {}, []
    run_id = uuid.uuid4().hex[:8]  # fresh keys: never reuse a result of an earlier run
    try:
        for key, args in tasks:
            fut = client.submit(single_threaded, fn, *args, key=f"specgeo-{run_id}-{key}",
                                pure=False, retries=retries)
            names[fut.key] = key
            futures.append(fut)
        for fut in as_completed(futures):
            try:
                res = fut.result()
            except Exception as exc:  # noqa: BLE001 - after the retries: reported, not fatal
                res = exc
            yield names[fut.key], res
            fut.release()
    finally:
        for fut in futures:
            fut.release()
        client.close()
        if cluster is not None:
            cluster.close()


def progress_bar(desc: str = "indexing", file=None) -> Callable:
    """A ``progress(done, total, key)`` callable drawing a tqdm bar on stderr."""
    from tqdm import tqdm

    bar = {}

    def update(done, total, key):
        if "bar" not in bar:
            bar["bar"] = tqdm(total=total, desc=desc, unit="shape", file=file or sys.stderr)
        bar["bar"].set_postfix_str(str(key)[-30:], refresh=False)
        bar["bar"].update(done - bar["bar"].n)
        if done == total:
            bar["bar"].close()
    return update


__all__ = ["run", "single_threaded", "progress_bar", "tls_security", "local_cluster"]
