"""Shards: a range of a cell's trials, run in this process or on a worker (no I/O).

Trial t draws from a stream that depends only on ``(cell seed, t)``
(:func:`stratbench.core.streams.trial_generator`), so the estimates of a cell split into
shards, concatenated in trial order, equal those of one batch: every executor and every
sharding gives the same table.
"""

from __future__ import annotations

import dataclasses
import os
import socket
import statistics
from dataclasses import dataclass
from typing import Any, Sequence

import torch

from ..core.threads import torch_threads
from ..engine.trials import TrialResult, run_trials
from .cells import Cell, CellObjects
from .config import Experiment

#: a shard that runs in less than this many seconds is run again, to time it by a median
MIN_TIMED_SECONDS = 0.05
#: at most this many runs of one shard for its timing
MAX_TIMING_RUNS = 9


@dataclass(frozen=True)
class Shard:
    """Trials ``first .. first + count - 1`` of one cell, with everything a worker needs.

    The built objects travel with the shard, so a worker needs stratbench but not the
    registrations of the process that planned the run. Made by :func:`shards_of`.

    Attributes
    ----------
    position : int
        The cell's position in the config's cell order.
    first, count : int
        The first trial and the number of trials.
    integrand : Integrand
        The cell's integrand, built in its dim.
    sampler : Sampler
        The cell's layout.
    warp : Warp or None
        The cell's warp (None: the integrand domain's uniform warp).
    dim, n : int
        Dimension and points per trial.
    seed : int
        The cell's seed (:meth:`Cell.seed`); trial t draws from ``(seed, t)``.
    dtype : str
        ``"float64"`` or ``"float32"``.
    device : str
        The torch device, e.g. ``"cpu"``.
    memory_budget : int or None
        Bytes the engine may use (None: its default).
    threads : int or None
        Torch threads to run with (None: leave the worker's setting).
    technique : Technique or None
        The cell's technique (None: plain).
    image : (int, int) or None
        ``(width, height)`` when the trials are the pixels of an image.
    """

    position: int
    first: int
    count: int
    integrand: Any
    sampler: Any
    warp: Any
    dim: int
    n: int
    seed: int
    dtype: str
    device: str
    memory_budget: Any
    threads: int | None = None
    technique: Any = None
    image: tuple[int, int] | None = None

    @property
    def name(self) -> str:
        """A stable name: position and trial range."""
        return f"cell{self.position}-trials{self.first}-{self.first + self.count}"


@dataclass(frozen=True)
class ShardResult:
    """The estimates of one shard and where and how long they took.

    Made by :func:`run_shard`.

    Attributes
    ----------
    position : int
        The cell's position in the config's cell order.
    first, count : int
        The shard's first trial and number of trials.
    trial : TrialResult
        The engine's result: the ``count`` estimates and the (median) seconds.
    threads : int
        Torch threads the shard ran with.
    worker : str
        The worker that ran it (``"in-process"``, or a Dask worker's name and address).
    host : str
        Host name of the machine that ran it.
    pid : int
        Process id that ran it.
    timing_runs : int
        Runs timed for ``trial.seconds`` (see :func:`run_shard`).
    """

    position: int
    first: int
    count: int
    trial: TrialResult
    threads: int
    worker: str
    host: str
    pid: int
    timing_runs: int = 1

    def record(self) -> dict[str, Any]:
        """Describe the shard as it is stored with its cell.

        Returns
        -------
        dict
            ``first``, ``count``, ``seconds``, ``timing_runs``, ``threads``, ``worker``,
            ``host`` and ``pid`` (JSON-able; the estimates are in the cell's row).
        """
        return {"first": self.first, "count": self.count, "seconds": self.trial.seconds,
                "timing_runs": self.timing_runs, "threads": self.threads,
                "worker": self.worker, "host": self.host, "pid": self.pid}


def shards_of(cell: Cell, position: int, experiment: Experiment, objects: CellObjects,
              ranges: Sequence[tuple[int, int]] | None = None,
              threads: int | None = None) -> list[Shard]:
    """Cut a cell into shards.

    Parameters
    ----------
    cell : Cell
        The cell.
    position : int
        Its position in the config's cell order (carried by the shards and their results).
    experiment : Experiment
        The validated config (trials, seed, dtype, device, memory budget).
    objects : CellObjects
        The run's built objects; the shards carry the cell's integrand, sampler and warp.
    ranges : sequence of (int, int), optional
        ``(first, count)`` trial ranges, one shard each (default: all trials in one shard).
    threads : int, optional
        Torch threads each shard runs with (default: the running process's setting).

    Returns
    -------
    list of Shard
        One shard per range, in the order of ``ranges``.
    """
    ranges = ranges or [(0, experiment.trials)]
    common = dict(
        position=position, integrand=objects.integrand(cell.integrand, cell.dim),
        sampler=objects.sampler(cell.layout), warp=objects.warp(cell.integrand, cell.warp),
        technique=objects.technique(cell.technique),
        dim=cell.dim, n=cell.n, seed=cell.seed(experiment.seed), dtype=experiment.dtype,
        device=experiment.device, memory_budget=experiment.memory_budget, threads=threads,
        image=getattr(experiment, "image", None))
    return [Shard(first=first, count=count, **common) for first, count in ranges]


def run_shard(shard: Shard, worker: str = "in-process", *, repeat_quick: bool = True
              ) -> ShardResult:
    """Run one shard's trials (no I/O).

    A shard that takes less than :data:`MIN_TIMED_SECONDS` is run again (unless
    ``repeat_quick`` is False), up to :data:`MAX_TIMING_RUNS` runs in all or until the runs
    add up to that time, and its seconds are the median run's: a single run of a few
    milliseconds is mostly timer and first-call noise, which would make the speed-against-error
    curves zigzag at small N. The estimates are those of the first run (every run draws the
    same streams).

    Parameters
    ----------
    shard : Shard
        The shard to run.
    worker : str
        Name of what runs it, recorded in the result (default ``"in-process"``).
    repeat_quick : bool
        Run a quick shard again to time it by a median (default True; a pilot turns it off).

    Returns
    -------
    ShardResult
        The estimates, the median seconds, the number of timed runs, and the threads, host
        and pid that ran them.
    """
    with torch_threads(shard.threads):
        trial = _run_shard_trials(shard)
        seconds = [trial.seconds]
        while repeat_quick and sum(seconds) < MIN_TIMED_SECONDS and \
                len(seconds) < MAX_TIMING_RUNS:
            seconds.append(_run_shard_trials(shard).seconds)
        threads = torch.get_num_threads()
    trial = dataclasses.replace(trial, seconds=statistics.median(seconds))
    return ShardResult(shard.position, shard.first, shard.count, trial, threads, worker,
                       socket.gethostname(), os.getpid(), timing_runs=len(seconds))


def _run_shard_trials(shard: Shard) -> TrialResult:
    return run_trials(
        shard.integrand, shard.sampler, dim=shard.dim, n=shard.n, trials=shard.count,
        seed=shard.seed, warp=shard.warp, dtype=getattr(torch, shard.dtype),
        device=shard.device, memory_budget=shard.memory_budget, first_trial=shard.first,
        technique=shard.technique, image=shard.image)
