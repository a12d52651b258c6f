"""Shards on a Dask cluster (``dask.distributed``): a local process cluster (``--workers N``)
or any running scheduler (``--scheduler ADDRESS``, e.g. one that ``dask-jobqueue`` started on
Slurm).

Only the client writes results: workers return each batch's estimates and timings, and the
run writes a cell when its last shard arrives. A worker that dies mid-shard has its shards
rerun elsewhere by the scheduler (the numbers do not change: a trial's stream depends on the
cell's seed and the trial's index only). A shard that raises fails the run with the same
error, and the same message, as in this process: the run waits for the batches planned
before the failing one and raises the earliest failure, so the error is the one an
in-process run meets first.

This module imports ``distributed``; nothing else in stratbench does, so a run without a
client never imports Dask.
"""

from __future__ import annotations

import logging
import os
import secrets
import socket
import sys
from contextlib import contextmanager
from typing import Iterable, Iterator, Sequence

import cloudpickle
from distributed import Client, LocalCluster, as_completed, get_worker

from ..core.interrupts import children_ignore_interrupts
from .cells import Cell, CellObjects
from .shards import Shard, ShardResult, run_shard
from .config import Experiment
from .shard_sizes import DEFAULT_SHARD_SECONDS, Batch, ExecutorError, pilot_costs, plan_shards

#: seconds to wait for a scheduler to answer before giving up
CONNECT_TIMEOUT = 10.0
#: attempts at starting a local cluster whose workers die while they start
START_ATTEMPTS = 3
#: module names under which plugin files are imported (see :mod:`stratbench.core.plugins`)
PLUGIN_FILE_PREFIX = "stratbench_plugin_"


def connect(address: str, timeout: float | None = None) -> Client:
    """Connect to a running Dask scheduler.

    Parameters
    ----------
    address : str
        The scheduler's address, e.g. ``"tcp://10.0.0.5:8786"``.
    timeout : float, optional
        Seconds to wait for it to answer (default :data:`CONNECT_TIMEOUT`).

    Returns
    -------
    distributed.Client
        A client of that scheduler (not set as Dask's default client).

    Raises
    ------
    ExecutorError
        If no scheduler answers there within ``timeout`` seconds (or the address is
        malformed).
    """
    timeout = CONNECT_TIMEOUT if timeout is None else timeout
    try:
        return Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ExecutorError(f"cannot reach the Dask scheduler at {address} within {timeout:g} "
                            f"s ({type(exc).__name__}: {exc})") from None


@contextmanager
def local_cluster(workers: int, threads_per_worker: int = 1, *,
                  oversubscribe: bool = False, notify=None) -> Iterator[Client]:
    """Start a local cluster of worker processes for the length of a ``with`` block.

    The cluster is a ``LocalCluster`` of ``workers`` processes, each running one task at a
    time with ``threads_per_worker`` torch threads; client and cluster are closed on exit.
    The workers start with SIGINT ignored (:func:`~stratbench.core.interrupts.
    children_ignore_interrupts`): a Ctrl-C ends the run in this process alone, with its one
    clean message, and the cluster is closed. A worker that dies while the cluster starts (its nanny then fails to start) does not end
    the run: the cluster is started again, up to :data:`START_ATTEMPTS` times, and
    ``notify`` says so. A worker lost once the cluster runs has its shards rerun on the
    others by the scheduler.

    Parameters
    ----------
    workers : int
        Worker processes (>= 1).
    threads_per_worker : int
        Torch threads each worker's shards run with (>= 1, default 1).
    oversubscribe : bool
        Allow ``workers * threads_per_worker`` to exceed this machine's cores (default False).
    notify : callable, optional
        ``notify(message)`` is called when a start is retried (default: print to stderr).

    Yields
    ------
    distributed.Client
        A client of the new cluster; :class:`DaskExecutor` reads its threads per worker.

    Raises
    ------
    ExecutorError
        If ``workers`` or ``threads_per_worker`` is not an int >= 1, if
        ``workers * threads_per_worker`` exceeds this machine's cores and ``oversubscribe``
        is not set, or if no attempt started the workers.
    """
    for name, value in (("workers", workers), ("threads per worker", threads_per_worker)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ExecutorError(f"{name} must be an int >= 1, got {value!r}")
    cores = os.cpu_count() or 1
    if workers * threads_per_worker > cores and not oversubscribe:
        raise ExecutorError(
            f"--workers {workers} x {threads_per_worker} threads = "
            f"{workers * threads_per_worker} exceeds the {cores} cores of this machine; use "
            f"fewer, or pass --oversubscribe to run anyway")
    with children_ignore_interrupts():  # Ctrl-C stops this process, not each worker loudly
        cluster = _start_local_cluster(workers, notify)
    client = Client(cluster, set_as_default=False)
    client.stratbench_threads = threads_per_worker
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def _start_local_cluster(workers: int, notify=None) -> LocalCluster:
    """``LocalCluster(n_workers=workers)``, started again where a worker dies while starting
    (a failed start closes what it started)."""
    notify = notify or (lambda message: print(message, file=sys.stderr))
    failure = None
    for attempt in range(1, START_ATTEMPTS + 1):
        try:
            return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                dashboard_address=":0", silence_logs=logging.CRITICAL)
        except Exception as exc:  # distributed raises RuntimeError("Nanny failed to start")
            failure = exc
            if attempt < START_ATTEMPTS:
                notify(f"stratbench: a Dask worker died while the local cluster started "
                       f"({type(exc).__name__}: {exc}); starting it again (attempt "
                       f"{attempt + 1} of {START_ATTEMPTS})")
    raise ExecutorError(f"the local Dask cluster of {workers} workers failed to start "
                        f"{START_ATTEMPTS} times (last: {type(failure).__name__}: {failure})")


def _pack(batch: Sequence[Shard]) -> bytes:
    """A batch as cloudpickle bytes: classes defined in the client's ``__main__`` or in a plugin
    file (``--plugin my_layouts.py``) travel by value, so workers need only stratbench and the
    packages it imports by name."""
    for name, module in list(sys.modules.items()):
        if name.startswith(PLUGIN_FILE_PREFIX) and module is not None:
            cloudpickle.register_pickle_by_value(module)
    return cloudpickle.dumps(list(batch))


def _run_batch(payload: bytes) -> list[ShardResult]:
    """Run a batch of shards on a worker (the task Dask ships)."""
    shards = cloudpickle.loads(payload)
    try:
        worker = get_worker()
        name = f"{worker.name}@{worker.address}"
    except ValueError:
        name = f"pid {os.getpid()}@{socket.gethostname()}"
    return [run_shard(shard, worker=name) for shard in shards]


class DaskExecutor:
    """Run batches of shards on the workers of ``client``.

    Parameters
    ----------
    client : distributed.Client
        A client of any Dask cluster whose workers can import stratbench.
    threads : int, optional
        torch threads per shard (default: the config's ``threads``, else 1).
    shard_seconds : float
        Target seconds per shard and per batch of tiny shards (0: one shard per task).
    max_shard_trials : int, optional
        Cut cells into shards of at most this many trials (whatever their cost).
    """

    kind = "dask"

    def __init__(self, client: Client, *, threads: int | None = None,
                 shard_seconds: float = DEFAULT_SHARD_SECONDS,
                 max_shard_trials: int | None = None):
        self.client = client
        self.threads = threads or getattr(client, "stratbench_threads", None)
        self.shard_seconds = shard_seconds
        self.max_shard_trials = max_shard_trials
        self._futures: list = []
        self.batches = 0

    def describe(self) -> dict:
        """Describe the cluster that runs the shards, for the manifest and the report.

        Returns
        -------
        dict
            ``kind`` (``"dask"``), ``scheduler`` (its address), ``workers`` (how many),
            ``worker_threads`` (the distinct Dask thread counts of the workers),
            ``threads_per_worker`` (torch threads per shard), ``dashboard`` (its link, or
            None), ``shard_seconds`` and ``max_shard_trials``.
        """
        info = self.client.scheduler_info()
        workers = info.get("workers", {})
        dashboard = self.client.dashboard_link if "dashboard" in info.get("services", {}) \
            else None
        return {"kind": self.kind, "scheduler": self.client.scheduler.address,
                "workers": len(workers),
                "worker_threads": sorted({w.get("nthreads") for w in workers.values()}),
                "threads_per_worker": self.threads, "dashboard": dashboard,
                "shard_seconds": self.shard_seconds, "max_shard_trials": self.max_shard_trials}

    def plan(self, cells: Sequence[tuple[int, Cell]], experiment: Experiment,
             objects: CellObjects) -> list[Batch]:
        """Plan the shards of the pending cells, sized from a pilot run.

        Without a ``threads`` of its own (or of a local cluster), the executor takes the
        config's ``threads``, else 1.

        Parameters
        ----------
        cells : sequence of (int, Cell)
            The cells to run, each with its position in the config's cell order.
        experiment : Experiment
            The validated config.
        objects : CellObjects
            The run's built objects.

        Returns
        -------
        list of Batch
            Batches of shards of about ``shard_seconds`` each
            (:func:`~stratbench.experiment.shard_sizes.pilot_costs` and
            :func:`~stratbench.experiment.shard_sizes.plan_shards`; no pilot when
            ``shard_seconds`` is 0).
        """
        self.threads = self.threads or experiment.threads or 1
        costs = pilot_costs(cells, experiment, objects, self.threads) \
            if self.shard_seconds > 0 else {}
        batches = plan_shards(cells, experiment, objects, costs,
                              shard_seconds=self.shard_seconds,
                              max_shard_trials=self.max_shard_trials, threads=self.threads)
        self.batches = len(batches)
        return batches

    def run(self, batches: Iterable[Batch]) -> Iterator[list[ShardResult]]:
        """Submit every batch to the cluster and yield the results as they arrive.

        After a failure the batches planned after it are cancelled; the failure is raised
        once every batch planned before it has arrived, and the earliest failure is the one
        raised, so the error is the one an in-process run meets first.

        Parameters
        ----------
        batches : iterable of Batch
            Batches as :meth:`plan` made them.

        Yields
        ------
        list of ShardResult
            Each batch's results, in the order the batches finish.
        """
        batches = list(batches)
        token = secrets.token_hex(4)
        futures = [self.client.submit(_run_batch, _pack(batch), key=f"stratbench-{token}-{i}",
                                      pure=False) for i, batch in enumerate(batches)]
        self._futures = futures
        order = {future.key: i for i, future in enumerate(futures)}
        waiting = set(range(len(futures)))
        failures: dict[int, BaseException] = {}

        def fail(i: int, exc: BaseException) -> None:
            failures[i] = exc
            later = [j for j in waiting if j > min(failures)]
            self.client.cancel([futures[j] for j in later])
            waiting.difference_update(later)

        for future in as_completed(futures, loop=self.client.loop):
            i = order[future.key]
            if i not in waiting:  # cancelled after an earlier failure, or seen already
                continue
            try:
                result = future.result()  # waits if the task was rescheduled meanwhile
            except Exception as exc:
                waiting.discard(i)
                fail(i, exc)
            else:
                waiting.discard(i)
                yield result
            if failures and not any(j < min(failures) for j in waiting):
                break
        for i in sorted(waiting):  # a task the iterator let pass while its worker died
            if failures and i > min(failures):
                break
            try:
                yield futures[i].result()
            except Exception as exc:
                fail(i, exc)
                break
        if failures:
            raise failures[min(failures)]

    def close(self) -> None:
        """Cancel the submitted batches that have not finished (after an error or an
        interrupt); the client itself stays open."""
        pending = [f for f in self._futures if not f.done()]
        if pending:
            self.client.cancel(pending)
        self._futures = []
