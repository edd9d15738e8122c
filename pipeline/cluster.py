"""Where the sweep runs: a dask LocalCluster on this machine, or an existing scheduler.

A local cluster (worker processes or threads) listens on 127.0.0.1 only — scheduler,
workers and dashboard — unless ``cluster.host`` / ``cluster.dashboard_address`` say
otherwise. Joining ``cluster.address`` connects or ends, with one line, within
``cluster.connect_timeout`` seconds, also when the other side accepts and never answers.
"""

from __future__ import annotations

import asyncio
import dataclasses
import logging
import re
import shutil
import signal
import threading
from contextlib import ExitStack, contextmanager

import dask
from distributed import Client, LocalCluster
from distributed.core import Status

from .config import ClusterConfig


class ClusterError(RuntimeError):
    """The cluster could not be reached or started; ``str()`` is one line."""


def _join(address: str, timeout: float) -> Client:
    """``Client(address)`` with a hard deadline: the connect timeout of distributed does not cover a
    listener that accepts and never speaks, so the attempt runs in a daemon thread and is abandoned."""
    box: dict = {}

    def attempt():
        try:
            box["client"] = Client(address, timeout=f"{timeout}s")
        except Exception as exc:   # noqa: BLE001 (reported below as one line)
            box["error"] = exc

    thread = threading.Thread(target=attempt, daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    if "client" in box:
        return box["client"]
    why = f"{type(box['error']).__name__}: {str(box['error']).splitlines()[0] if str(box['error']) else ''}" \
        if "error" in box else "no answer"
    raise ClusterError(f"cluster.address: could not join the dask scheduler at {address} within "
                       f"{timeout:g} s ({why}); is it running? (cluster.connect_timeout sets the wait)")


#: The local workers' environment, set before they start: distributed gives every worker process
#: MALLOC_TRIM_THRESHOLD_=65536, which also switches off glibc's adaptive mmap threshold, so every array over
#: 128 KiB is fresh pages from the kernel, given back when freed. A map block allocates its windows' samples
#: (up to 14 MB) again and again: with that setting a Fig. 12 block faulted in 6× the pages and took
#: 1.5–2.6× as long as in a plain process. None leaves glibc's default (a value in the environment is kept).
WORKER_ENVIRON = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


def workers_write(cfg: ClusterConfig) -> bool:
    """Whether the workers write their blocks into the store: ``cfg.workers_write``, else only those of a
    local cluster (the same machine and paths; elsewhere the outputs may not be shared)."""
    if cfg.workers_write is not None:
        return bool(cfg.workers_write)
    return not cfg.address and not cfg.jobqueue


@contextmanager
def client(cfg: ClusterConfig):
    """A ``distributed.Client``: joins ``cfg.address`` if given, else starts a LocalCluster."""
    for name in ("distributed", "bokeh", "tornado"):
        logging.getLogger(name).setLevel(logging.ERROR)
    if cfg.address:
        c = _join(cfg.address, float(cfg.connect_timeout))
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
    where = {"host": cfg.host} if cfg.processes else {}      # threads talk in-process (inproc://), no port
    with dask.config.set(WORKER_ENVIRON):
        cluster = LocalCluster(n_workers=cfg.n_workers, threads_per_worker=cfg.threads_per_worker,
                               processes=cfg.processes, dashboard_address=cfg.dashboard_address,
                               worker_dashboard_address=f"{cfg.host}:0", silence_logs=logging.ERROR, **where)
    c = Client(cluster)
    port = c.scheduler_info().get("services", {}).get("dashboard")
    host = cfg.dashboard_address.rpartition(":")[0] or "0.0.0.0"
    print(f"dask: LocalCluster with {cfg.n_workers} worker(s) × {cfg.threads_per_worker} thread(s); "
          f"dashboard: http://{host}:{port}/status", flush=True)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


class Shared:
    """One cluster for many figures in one process (``python -m pipeline.figures``): called like
    :func:`client`, it starts a cluster the first time a config asks for one and hands the same client
    to every later figure with that cluster config (the progress setting aside); :meth:`close` (or
    leaving a ``with`` block) closes them all. Figures computed side by side in threads may call it at
    once: a cluster is started once. ``started_hook(client)`` is called on every cluster it starts."""

    def __init__(self, started_hook=None):
        self._stack = ExitStack()
        self._clients: dict[str, Client] = {}
        self._lock = threading.Lock()
        self._hook = started_hook

    @contextmanager
    def __call__(self, cfg: ClusterConfig):
        key = repr({k: v for k, v in dataclasses.asdict(cfg).items() if k != "progress"})
        with self._lock:
            if key not in self._clients:
                self._clients[key] = self._stack.enter_context(client(cfg))
                if self._hook is not None:
                    self._hook(self._clients[key])
        yield self._clients[key]

    @property
    def started(self) -> int:
        return len(self._clients)

    def close(self) -> None:
        self._clients.clear()
        self._stack.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


JOBQUEUE_KINDS = {"slurm": "SLURMCluster", "pbs": "PBSCluster", "sge": "SGECluster", "lsf": "LSFCluster",
                  "htcondor": "HTCondorCluster"}


def _jobqueue_cluster(opts: dict):
    """A dask-jobqueue cluster with its jobs submitted: a submit command that is missing or refuses
    the job ends here in one line (dask-jobqueue would log a traceback and wait for workers forever)."""
    ctrl_c = signal.getsignal(signal.SIGINT)
    try:
        import dask_jobqueue  # noqa: PLC0415 (an optional dependency, needed only on a batch system)
    except ImportError:
        raise SystemExit("error: cluster.jobqueue: needs dask-jobqueue (pip install dask-jobqueue)") from None
    finally:   # importing dask_jobqueue sets SIGINT to sys.exit(): Ctrl-C would end a stage silently, status 0
        signal.signal(signal.SIGINT, ctrl_c)
    kind = str(opts.pop("kind", "slurm"))
    jobs = int(opts.pop("jobs", 1))
    if kind not in JOBQUEUE_KINDS:
        raise SystemExit(f"error: cluster.jobqueue.kind: unknown {kind!r}; known: {', '.join(JOBQUEUE_KINDS)}")
    cls = getattr(dask_jobqueue, JOBQUEUE_KINDS[kind])
    submit = cls.job_cls.submit_command.split()[0]
    if shutil.which(submit) is None:
        raise ClusterError(f"cluster.jobqueue: {submit} not found on PATH (kind {kind} submits its jobs with it); "
                           "run on the batch system's login node")
    cluster = cls(**opts)
    try:
        cluster.sync(_submit, cluster, jobs)
    except (RuntimeError, ValueError) as exc:   # the command failed / printed no job id
        for job in cluster.workers.values():
            if job.status == Status.created:    # not submitted: close() expects every job started or failed
                job.status = Status.failed
        cluster.close()
        raise ClusterError(f"cluster.jobqueue: {submit} did not submit the job: {_submit_error(exc)}") from None
    return cluster


async def _submit(cluster, jobs: int) -> None:
    """``scale(jobs=…)`` only schedules the submissions (a failed one is then logged, and the stage waits
    for workers forever): here the same task is awaited, so a submission that fails raises."""
    quiet = logging.getLogger("tornado.application")     # which would log that same error, as a traceback
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)
    try:
        cluster.scale(jobs=jobs)          # queues cluster._correct_state on this loop, behind us
        await cluster._correct_state()    # starts that task now; the queued call then finds and returns it
    finally:
        await asyncio.sleep(0)            # tornado's own look at the task's result comes right after ours
        quiet.setLevel(level)


def _submit_error(exc: Exception) -> str:
    """The last line the submit command wrote to stderr, else its exit code, else the error's first line."""
    text = str(exc)
    stderr = [line.strip() for line in text.partition("\nstderr:\n")[2].splitlines() if line.strip()]
    code = re.search(r"^Exit code: (\d+)$", text, re.M)
    return stderr[-1] if stderr else f"exit code {code.group(1)}" if code else text.strip().splitlines()[0]
