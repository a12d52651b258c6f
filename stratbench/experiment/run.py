"""Experiments: load a config, expand it into cells, run them, and store the tables.

The pieces: :mod:`.cells` (what a cell is), :mod:`.shards` (running a range of a cell's
trials), :mod:`.rows` (a cell's table row), :mod:`.executors` (where shards run: this process,
or Dask), :mod:`.store` (the result directory: lock, atomic cells, resume) and
:mod:`.progress`. :func:`run_and_store` joins them; rendering the stored tables is the
report's business (:func:`stratbench.pipeline.run_experiment` does both).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import pandas as pd
import torch

from ..analysis.group_fits import fit_table
from ..core.errors import StratbenchError
from ..core.threads import torch_threads
from .cells import Cell, CellObjects, expand_cells, resolved_ns
from .rows import CELL_COLUMNS, ERROR_IMAGE, LABEL_COLUMNS, assemble_row, run_cell
from .shards import ShardResult
from .config import Experiment, parse_config, read_yaml
from .executors import DEFAULT_SHARD_SECONDS, InProcessExecutor
from .preflight import check_plan
from .pictures import pixel_picture
from .progress import Progress
from .discrepancy_columns import PICTURES_FILE
from .discrepancy_columns import pictures as quality_pictures
from ..core.files import write_json
from ..core.provenance import file_identity
from .store import COMPLETE, ResultStore, write_error_image, write_pixels

__all__ = ["CELL_COLUMNS", "LABEL_COLUMNS", "Cell", "ExperimentResult", "cells_table",
           "expand_cells", "load_config", "resolved_ns", "run_and_store", "run_cell"]


@dataclass(frozen=True)
class ExperimentResult:
    """The tables of a run.

    Attributes
    ----------
    experiment : Experiment
        The validated config.
    cells : pandas.DataFrame
        One row per cell: :func:`stratbench.analysis.summarise`'s columns plus the labels.
    fits : pandas.DataFrame
        One row per integrand x dim x layout x warp (see :func:`stratbench.analysis.group_fits.fit_table`).
    out : pathlib.Path or None
        The result directory, when one was written.
    executor : dict
        What ran the shards (kind, workers, threads).
    """

    experiment: Experiment
    cells: pd.DataFrame
    fits: pd.DataFrame
    out: Path | None = None
    executor: dict | None = None


def load_config(source: str | Path | Mapping | Experiment) -> Experiment:
    """Read (a YAML path) and validate a config in full, running nothing.

    Parameters
    ----------
    source : str, pathlib.Path, mapping or Experiment
        A YAML file, the parsed data, or an Experiment (returned as is). A relative
        ``plugins:`` path of a file is found in the file's folder (of data: in the current
        directory).

    Returns
    -------
    Experiment
        The typed, frozen config.

    Raises
    ------
    ConfigError
        Every problem found, each with its key path (``layouts[1].per_stratum``).
    """
    if isinstance(source, Experiment):
        return source
    base = None
    if isinstance(source, (str, Path)):
        base = Path(source).resolve().parent  # a relative plugin path is the config's
        source = read_yaml(source)
    experiment = parse_config(dict(source) if isinstance(source, Mapping) else source,
                              base=base)
    check_plan(experiment, expand_cells(experiment))
    return experiment


def _config_data(experiment: Experiment) -> dict:
    """The config as it is stored in (and compared with) a manifest: JSON round-tripped."""
    return json.loads(json.dumps(experiment.to_dict()))


def cells_table(rows: list[dict]) -> pd.DataFrame:
    """Build the tidy cells table from cell rows.

    Parameters
    ----------
    rows : list of dict
        One row per cell, as :func:`~stratbench.experiment.rows.assemble_row` makes them.

    Returns
    -------
    pandas.DataFrame
        One row per cell, in the order of ``rows``: the columns :data:`CELL_COLUMNS`, then
        those the first row adds (the discrepancy columns of a config's ``quality``).
    """
    extra = [key for key in (rows[0] if rows else {}) if key not in CELL_COLUMNS]
    return pd.DataFrame(rows, columns=CELL_COLUMNS + extra)


def run_and_store(
    source: str | Path | Mapping | Experiment,
    out: str | Path | None = None,
    *,
    force: bool = False,
    resume: bool = False,
    progress: bool = False,
    client: Any = None,
    shard_seconds: float = DEFAULT_SHARD_SECONDS,
    max_shard_trials: int | None = None,
) -> ExperimentResult:
    """Validate a config in full, run every cell, fit the slopes, and store the tables.

    With ``out`` the tables, the manifest and the pictures' data are written there; no
    report is rendered (see :func:`stratbench.pipeline.run_experiment`).

    Parameters
    ----------
    source : str, pathlib.Path, mapping or Experiment
        The config (a YAML path is recorded in the manifest with its hash).
    out : str or pathlib.Path, optional
        Result directory; nothing is written without it. Each finished cell is written at
        once, so an interrupted run keeps its cells. The directory is locked while the run
        writes (a second run into it is refused; a killed run's lock is taken over).
    force : bool
        Overwrite existing results in ``out``.
    resume : bool
        Complete an interrupted run in ``out``: cells already there are kept (the stored config
        must equal this one), the others run with the same seeds, so the tables equal those of
        an uninterrupted run, whichever executor ran before.
    progress : bool
        Report progress on stderr: a bar on a terminal, otherwise a line every few seconds.
    client : distributed.Client, optional
        Run the shards on this Dask cluster (the results are identical to an in-process run).
        Without it everything runs in this process and Dask is not imported.
    shard_seconds : float
        With ``client``: target seconds of work per shard, from a pilot's cost estimate (0: one
        shard per task, no batching).
    max_shard_trials : int, optional
        With ``client``: cut each cell into shards of at most this many trials.

    Returns
    -------
    ExperimentResult
        ``.cells`` and ``.fits`` DataFrames.

    Raises
    ------
    ConfigError
        The config is invalid (nothing ran).
    ResultsError
        ``out`` is a file, holds results and neither ``force`` nor a matching ``resume`` was
        given, ``resume`` found nothing to resume, or another run is writing there.
    """
    config_file = file_identity(source) if isinstance(source, (str, Path)) else None
    experiment = load_config(source)
    cells = expand_cells(experiment)
    if client is None:
        executor = InProcessExecutor()
    else:
        from .dask_executor import DaskExecutor

        executor = DaskExecutor(client, shard_seconds=shard_seconds,
                                max_shard_trials=max_shard_trials)
    try:
        with torch_threads(experiment.threads):
            return _run(experiment, cells, executor, out, force, resume, progress, config_file)
    finally:
        executor.close()


def _run(experiment: Experiment, cells: list[Cell], executor, out, force: bool, resume: bool,
         progress: bool, config_file: dict | None) -> ExperimentResult:
    described = executor.describe()
    store = None if out is None else ResultStore.open(
        out, config=_config_data(experiment), cells=[(c.id, c.key) for c in cells],
        resolved_ns=resolved_ns(cells), force=force, resume=resume, config_file=config_file,
        executor=described)
    try:
        done = {} if store is None else {cid: data["row"] for cid, data in store.done.items()}
        rows = _run_cells(cells, experiment, executor, store, done, progress)
        table = cells_table(rows)
        fits = fit_table(table)
        if store is not None:
            write_pixels(store.root, pixel_picture(experiment))
            if experiment.quality:
                write_json(store.dir.path(PICTURES_FILE), quality_pictures(experiment))
            store.finish(table, fits, executor=executor.describe(),
                         torch_threads=torch.get_num_threads())
    except BaseException as exc:
        if store is not None and store.manifest.get("status") != COMPLETE:
            store.record_stop(exc)
        raise
    finally:
        if store is not None:
            store.close()
    return ExperimentResult(experiment, table, fits, None if store is None else store.root,
                            described)


def _run_cells(cells: list[Cell], experiment: Experiment, executor, store: ResultStore | None,
               done: dict[str, dict], progress: bool) -> list[dict]:
    """Rows of every cell in order: those in ``done`` as stored, the others run on
    ``executor``, each written to ``store`` as soon as its last shard is in."""
    objects = CellObjects()
    rows: list[dict | None] = [done.get(cell.id) for cell in cells]
    pending = [(i, cell) for i, cell in enumerate(cells) if rows[i] is None]
    batches = executor.plan(pending, experiment, objects)
    shards_per_cell: dict[int, int] = {}
    for batch in batches:
        for shard in batch:
            shards_per_cell[shard.position] = shards_per_cell.get(shard.position, 0) + 1
    sharded = any(count > 1 for count in shards_per_cell.values()) or \
        any(len(batch) > 1 for batch in batches)
    unit, total = ("shards", sum(shards_per_cell.values())) if sharded else ("cells", len(pending))
    meter = Progress(total, experiment.name, unit, enabled=progress)
    dashboard = executor.describe().get("dashboard")
    if dashboard:
        meter.say(f"{experiment.name}: Dask dashboard at {dashboard}")
    arrived: dict[int, list[ShardResult]] = {}
    try:
        for results in executor.run(batches):
            for result in results:
                arrived.setdefault(result.position, []).append(result)
                if len(arrived[result.position]) == shards_per_cell[result.position]:
                    _finish_cell(result.position, cells, experiment, arrived, rows, store,
                                 objects)
            meter.update(len(results) if sharded else
                         sum(1 for r in results if r.position not in arrived))
    finally:
        meter.close()
    missing = [cells[i].label for i, row in enumerate(rows) if row is None]
    if missing:
        raise StratbenchError(f"the executor returned no result for {len(missing)} cell(s), "
                              f"e.g. {missing[0]}; run again with --resume")
    return rows


def _finish_cell(position: int, cells: list[Cell], experiment: Experiment,
                 arrived: dict[int, list[ShardResult]], rows: list, store, objects) -> None:
    cell = cells[position]
    results = arrived.pop(position)
    rows[position] = assemble_row(cell, experiment, results, objects)
    picture = rows[position].pop(ERROR_IMAGE, None)
    if store is not None and picture is not None:
        write_error_image(store.root, cell.id, {"key": cell.key, **picture})
    if store is not None:
        store.write_cell(cell.id, cell.key, rows[position], position=position,
                         shards=[r.record() for r in sorted(results, key=lambda r: r.first)])
