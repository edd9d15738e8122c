"""Where the sweep runs: a dask LocalCluster on this machine, or an existing scheduler."""

from __future__ import annotations

import logging
from contextlib import contextmanager

from distributed import Client, LocalCluster

from .config import ClusterConfig


@contextmanager
def client(cfg: ClusterConfig):
    """A ``distributed.Client``: joins ``cfg.address`` if given, else starts a LocalCluster."""
    for name in ("distributed", "bokeh", "tornado"):
        logging.getLogger(name).setLevel(logging.ERROR)
    if cfg.address:
        c = Client(cfg.address, timeout="20s")
        print(f"dask: joined scheduler {cfg.address} ({len(c.scheduler_info()['workers'])} workers); "
              f"dashboard: {c.dashboard_link}", flush=True)
        try:
            yield c
        finally:
            c.close()
        return
    if cfg.jobqueue:
        cluster = _jobqueue_cluster(dict(cfg.jobqueue))
        c = Client(cluster)
        print(f"dask: {type(cluster).__name__} ({cfg.jobqueue.get('jobs', 1)} job(s)); dashboard: {c.dashboard_link}",
              flush=True)
        try:
            yield c
        finally:
            c.close()
            cluster.close()
        return
    cluster = LocalCluster(n_workers=cfg.n_workers, threads_per_worker=cfg.threads_per_worker,
                           processes=cfg.processes, dashboard_address=":0", silence_logs=logging.ERROR)
    c = Client(cluster)
    print(f"dask: LocalCluster with {cfg.n_workers} worker(s) × {cfg.threads_per_worker} thread(s); "
          f"dashboard: {c.dashboard_link}", flush=True)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


JOBQUEUE_KINDS = {"slurm": "SLURMCluster", "pbs": "PBSCluster", "sge": "SGECluster", "lsf": "LSFCluster",
                  "htcondor": "HTCondorCluster"}


def _jobqueue_cluster(opts: dict):
    """A dask-jobqueue cluster (optional dependency: ``pip install dask-jobqueue`` on the login node)."""
    try:
        import dask_jobqueue  # noqa: PLC0415 (an optional dependency, needed only on a batch system)
    except ImportError:
        raise SystemExit("error: cluster.jobqueue: needs dask-jobqueue (pip install dask-jobqueue)") from None
    kind = str(opts.pop("kind", "slurm"))
    jobs = int(opts.pop("jobs", 1))
    if kind not in JOBQUEUE_KINDS:
        raise SystemExit(f"error: cluster.jobqueue.kind: unknown {kind!r}; known: {', '.join(JOBQUEUE_KINDS)}")
    cluster = getattr(dask_jobqueue, JOBQUEUE_KINDS[kind])(**opts)
    cluster.scale(jobs=jobs)
    return cluster
