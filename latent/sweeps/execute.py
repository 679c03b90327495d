"""Running a sweep: one Dask task per point, all its runs inside it, on one thread
(``simulate(workers=1)``: the kernel's own thread pool is off inside a task).

By default a :class:`distributed.LocalCluster` with one single-threaded worker process per core is
started and closed by :func:`run_sweep`; ``scheduler="tcp://host:port"`` (``--scheduler`` or
``$LATENT_DASK_SCHEDULER``) connects to any running Dask cluster instead. Workers return per-run
measures (a few numbers per run, never the per-step arrays), so they need no shared disk; the
client stores each finished point in the results store (:mod:`latent.storage.cache`) as it
arrives, and a point already stored is never submitted again, so an interrupted sweep resumes
where it stopped. A point's numbers depend on its configuration only, never on the worker, the
number of workers or the order in which points finish. Intervals (95% percentile bootstrap over
runs, seeded from the sweep's name, the point and the metric) are computed by the client from the
stored measures.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from latent.analysis.stats import DEFAULT_RESAMPLES, seeded
from latent.common.errors import LatentError
from latent.storage.cache import canonical_json, config_key, load_point, save_point
from latent.storage.cache import code_version as results_code_version
from latent.sweeps.metrics import METRICS, Point, _Results
from latent.sweeps.spec import Sweep

CONNECT_TIMEOUT = 10.0  # seconds to wait for a --scheduler to answer before giving up
SCHEDULER_ENV = "LATENT_DASK_SCHEDULER"


class SweepError(LatentError):
    """A sweep that cannot run: no scheduler, a worker on other code, a point that kept failing."""


CODE_ROOTS = ("latent.sweeps.execute",)  # the measures, the runner and the store


def code_version() -> str:
    """The results store's code version over this module's import closure (the metrics and the
    runner): a point is stored under it, and a worker on other code is refused."""
    return results_code_version(CODE_ROOTS)


@dataclass(frozen=True)
class PointTask:
    """What a worker needs: the point and the metric names (everything else is in the point)."""

    point: Point
    metrics: tuple[str, ...]


def compute_point(task: PointTask, workers: int | None = 1) -> dict:
    """Run every configuration of a point and return its per-run measures.

    The Dask task body: ``simulate(workers=1)`` (one thread per task); the result holds only the
    per-run measures (``{"data": {metric: array}, "seconds", "updates", "code", "worker"}``).
    ``workers=None`` spreads the point's runs over the kernel's threads (one per core: the
    in-process mode of :func:`run_sweep`); a run's numbers do not depend on the thread it ran on.
    """
    from latent.run.simulate import simulate

    results = _Results((group, simulate(config, workers=workers)) for group, config in task.point.configs)
    data: dict[str, np.ndarray] = {}
    for name in task.metrics:
        data[name] = np.asarray(METRICS[name].per_run(results, task.point), dtype=np.float64)
    return {
        "data": data,
        "seconds": float(sum(r.seconds for r in results.values())),
        "updates": int(sum(int(r.updates.sum()) for r in results.values())),
        "code": code_version(),
        "worker": f"{os.uname().nodename}:{os.getpid()}",
    }


@dataclass
class PointResult:
    point: Point
    data: dict[str, np.ndarray]
    seconds: float
    updates: int
    cached: bool


@dataclass
class SweepResult:
    sweep: Sweep
    points: list[PointResult]
    stats: dict = field(default_factory=dict)

    def summaries(self, resamples: int = DEFAULT_RESAMPLES, seed: int = 0) -> list[dict]:
        """Per point: ``{"params", "metrics": {name: {"mean", "low", "high", "n"}}, "cached"}``;
        each interval from its own Generator (seed, sweep name, point, metric)."""
        out = []
        for pr in self.points:
            metrics = {}
            for name in self.sweep.metrics:
                rng = seeded(seed, self.sweep.name, pr.point.label, name)
                metrics[name] = METRICS[name].estimate(pr.data[name], pr.point, rng, resamples)
            out.append(
                {"params": pr.point.params, "metrics": metrics, "cached": pr.cached, "seconds": round(pr.seconds, 6)}
            )
        return out


def _probe(address: str, timeout: float, source: str) -> None:
    """Ask ``address`` for its identity (Dask's ``identity`` message) and raise :class:`SweepError`
    unless a Dask scheduler answers within ``timeout`` seconds: nothing listening, a server that
    accepts the connection and says nothing (``distributed.Client`` would wait for it forever), one
    that answers in another protocol, or a Dask worker. It runs in its own thread and event loop
    (the caller may be inside one, a notebook's) and creates no ``Client``, so a refused address
    leaves nothing to be torn down (and reported) at exit."""
    import asyncio
    import threading

    from distributed.comm import connect

    async def ask():
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    box: dict = {}

    def run() -> None:
        try:
            box["reply"] = asyncio.run(asyncio.wait_for(ask(), timeout))
        except BaseException as exc:  # handed to the caller's thread
            box["error"] = exc

    thread = threading.Thread(target=run, name="latent-probe", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)  # wait_for ends it at the timeout; this is a backstop
    error = box.get("error")
    if thread.is_alive() or isinstance(error, (TimeoutError, asyncio.TimeoutError)):
        raise SweepError(f"{source} {address}: no Dask scheduler answered within {timeout:g} s (TimeoutError)")
    if isinstance(error, OSError):
        raise SweepError(f"{source} {address}: no Dask scheduler answered within {timeout:g} s (OSError)")
    if error is not None:
        raise SweepError(
            f"{source} {address}: answered, but not as a Dask scheduler ({type(error).__name__} reading its reply)"
        )
    reply = box.get("reply")
    kind = reply.get("type") if isinstance(reply, dict) else type(reply).__name__
    if kind != "Scheduler":
        raise SweepError(f"{source} {address}: answered, but not as a Dask scheduler (it is a {kind})")


def _connect(address: str, timeout: float, source: str = "--scheduler"):
    from distributed import Client
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme != "inproc":
            parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise SweepError(f"{source} {address}: not a scheduler address ({exc}); expected tcp://HOST:PORT") from None
    _probe(address, timeout, source)  # a Dask scheduler answers its identity, or one line within the timeout
    try:
        return Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise SweepError(
            f"{source} {address}: no Dask scheduler answered within {timeout:g} s ({type(exc).__name__})"
        ) from None
    except (ValueError, TypeError) as exc:
        raise SweepError(f"{source} {address}: not a scheduler address ({exc})") from None


def _local_cluster(workers: int):
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR
    )
    return Client(cluster, set_as_default=False), cluster


def point_key(task: PointTask) -> str:
    """SHA-256 of the point's configurations (their results-cache keys), metrics and code version."""
    payload = {
        "configs": {g: config_key(c) for g, c in task.point.configs},
        "metrics": sorted(task.metrics),
        "onset_trial": task.point.onset_trial,
        "code": code_version(),
    }
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()


def run_sweep(
    sweep: Sweep,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    inline: bool = False,
    in_process: bool = False,
    client=None,
    use_cache: bool = True,
    root: Path | None = None,
    yes: bool = False,
    connect_timeout: float = CONNECT_TIMEOUT,
    show_progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> SweepResult:
    """Run every point of ``sweep`` not already in the cache and return all points' measures.

    ``scheduler``: a Dask scheduler address to connect to (else ``$LATENT_DASK_SCHEDULER``, else a
    :class:`distributed.LocalCluster` of ``workers`` single-threaded processes, default one per
    core, started and closed here). ``client``: an existing :class:`distributed.Client` to use (left
    open). ``inline=True`` runs the points one after another in this
    process without Dask (the sequential baseline of ``benchmarks/sweep.py`` and the tests), each on
    one thread; ``in_process=True`` runs them one after another in this process too, each point's
    runs over the kernel's threads (``workers`` of them, default one per core): no cluster to
    start, for a sweep of seconds on this machine (the pipeline's, unless
    ``$LATENT_DASK_SCHEDULER`` names a cluster). Every point is checked before anything is submitted.
    """
    from tqdm import tqdm

    from latent.run.simulate import default_workers

    log = log or (lambda msg: print(f"latent: {msg}", file=sys.stderr))
    points = sweep.check(yes=yes)
    tasks = [PointTask(p, sweep.metrics) for p in points]
    keys = [point_key(t) for t in tasks]
    done: dict[int, PointResult] = {}
    if use_cache:
        for i, key in enumerate(keys):
            hit = load_point(key, root)
            if hit is not None:
                done[i] = PointResult(points[i], hit["data"], hit["seconds"], hit["updates"], cached=True)
    todo = [i for i in range(len(tasks)) if i not in done]
    stats = {"points": len(tasks), "cached": len(done), "computed": len(todo), "workers": 0}
    client_code = code_version()

    def finish(i: int, outcome: dict) -> None:
        if outcome.get("code", client_code) != client_code:
            raise SweepError(
                f"worker {outcome.get('worker')}: runs latent code {outcome['code']}, this client "
                f"{client_code}; install the same version on the workers"
            )
        if use_cache:
            try:
                save_point(keys[i], outcome, root)
            except OSError as exc:
                log(f"warning: cannot write the sweep cache ({exc}); continuing without it")
        done[i] = PointResult(points[i], outcome["data"], outcome["seconds"], outcome["updates"], cached=False)

    t0 = time.perf_counter()
    bar = tqdm(
        total=len(tasks),
        initial=len(tasks) - len(todo),
        desc=f"sweep {sweep.name}",
        unit="config",
        file=sys.stderr,
        leave=False,
        dynamic_ncols=True,
        delay=1.0,
        disable=not show_progress,
    )
    try:
        if todo and (inline or in_process):
            for i in todo:
                finish(i, compute_point(tasks[i], workers=workers or None) if in_process else compute_point(tasks[i]))
                bar.update(1)
        elif todo:
            if client is not None:
                _drive(client, tasks, keys, todo, finish, bar, log, stats)
            else:
                source = "--scheduler" if scheduler else f"${SCHEDULER_ENV}"
                scheduler = scheduler or os.environ.get(SCHEDULER_ENV) or None
                cluster = None
                if scheduler:
                    own = _connect(scheduler, connect_timeout, source)
                else:
                    own, cluster = _local_cluster(workers or default_workers())
                try:
                    _drive(own, tasks, keys, todo, finish, bar, log, stats)
                finally:
                    own.close()
                    if cluster is not None:
                        cluster.close()
    finally:
        bar.close()
    stats["wall_seconds"] = time.perf_counter() - t0
    return SweepResult(sweep, [done[i] for i in range(len(tasks))], stats)


def _dashboard(client, info: dict) -> str | None:
    """The dashboard's address if its status page is the dashboard (without bokeh the scheduler's
    HTTP server still reports a "dashboard" port, whose page says that bokeh is needed)."""
    import urllib.request

    if "dashboard" not in info.get("services", {}):
        return None
    try:
        link = client.dashboard_link
        with urllib.request.urlopen(link, timeout=2) as response:
            page = response.read(2000)
            return link if response.status == 200 and b"needs bokeh" not in page else None
    except Exception:
        return None


def _drive(client, tasks, keys, todo, finish, bar, log, stats) -> None:
    from distributed import as_completed

    info = client.scheduler_info()
    stats["workers"] = len(info.get("workers", {}))
    where = info.get("address", "")
    link = _dashboard(client, info)
    log(
        f"Dask scheduler {where}, {stats['workers']} worker(s)"
        + (
            f"; dashboard {link}"
            if link
            else "; no dashboard running (it needs bokeh: pip install 'latent[dashboard]')"
        )
    )
    if stats["workers"] == 0:
        log("waiting for workers to join the scheduler")
    futures = {client.submit(compute_point, tasks[i], key=f"latent-point-{keys[i]}", pure=False): i for i in todo}
    for future in as_completed(futures, loop=client.loop):
        i = futures[future]
        try:
            outcome = future.result()
        except Exception as exc:  # a point that failed on every retry (KilledWorker, ...)
            raise SweepError(f"point {tasks[i].point.label}: {type(exc).__name__}: {exc}") from None
        finish(i, outcome)
        future.release()
        bar.update(1)


def to_json(result: SweepResult, summaries: list[dict]) -> str:
    sweep = result.sweep
    base = sweep.base
    out = {
        "sweep": sweep.name,
        "maze": base.maze,
        "agent": base.agent,
        "runs": base.runs,
        "seed": base.seed,
        "base": {**base.canonical(), "params": base.params.relevant(base.agent)},
        "grid": {k: list(v) for k, v in sweep.grid},
        "metrics": list(sweep.metrics),
        "definitions": {m: METRICS[m].definition for m in sweep.metrics},
        "points": summaries,
        "stats": {k: (round(v, 6) if isinstance(v, float) else v) for k, v in result.stats.items()},
    }
    return json.dumps(_finite(out), allow_nan=False)


def _finite(x):
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x
