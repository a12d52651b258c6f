"""A cell's table row: its shards' estimates summarised, with its labels, theory and
discrepancies (a function of the shards' results; the analysis does the statistics)."""

from __future__ import annotations

import dataclasses
from typing import Sequence

import torch

from ..analysis.screen_error import (LOW_FREQUENCY_RADIUS, error_spectrum, low_frequency_error,
                                     white_share)
from ..analysis.sweep import COLUMNS, summarise
from ..core.errors import StratbenchValueError
from .cells import Cell, CellObjects
from .config import Experiment
from .coverage_columns import INTERVAL_COLUMNS, coverage_columns, interval_columns
from .discrepancy_columns import cell_discrepancies
from .shards import ShardResult, run_shard, shards_of

#: columns the experiment adds to :data:`stratbench.analysis.COLUMNS`
LABEL_COLUMNS = ["cell", "integrand_label", "layout_label", "warp_label", "additive",
                 "expected_slope", "log_power"]
#: the technique's columns (a table without techniques reads as plain throughout)
TECHNIQUE_COLUMNS = ["technique", "technique_label"]
CELL_COLUMNS = LABEL_COLUMNS[:4] + COLUMNS + LABEL_COLUMNS[4:] + INTERVAL_COLUMNS + TECHNIQUE_COLUMNS
#: the key of a row's error image payload (not a table column: the run stores it apart)
ERROR_IMAGE = "_error_image"


def screen_columns(trial) -> dict:
    """The screen-space columns of a run laid out as an image, and its error image.

    Parameters
    ----------
    trial : TrialResult
        A run with ``image`` set that covers the whole image.

    Returns
    -------
    dict
        ``low_frequency_error`` (share of the error's energy below
        :data:`~stratbench.analysis.screen_error.LOW_FREQUENCY_RADIUS` of the Nyquist
        frequency), ``low_frequency_white`` (white noise's expected share), ``error_rms``
        (root mean square error over the pixels), and under :data:`ERROR_IMAGE` the error
        image and its radially averaged spectrum as lists.
    """
    error = trial.error_image()
    width, height = trial.image
    spectrum = error_spectrum(error)
    return {"low_frequency_error": low_frequency_error(error),
            "low_frequency_white": white_share(height, width),
            "error_rms": spectrum.mean_square ** 0.5,
            ERROR_IMAGE: {"image": [width, height], "radius_cutoff": LOW_FREQUENCY_RADIUS,
                          "error": error.tolist(), "spectrum_radius": spectrum.radius.tolist(),
                          "spectrum_power": spectrum.power.tolist()}}


def assemble_row(cell: Cell, experiment: Experiment, results: Sequence[ShardResult],
                 objects: CellObjects | None = None) -> dict:
    """Assemble a cell's table row from the results of its shards.

    The shards' estimates are joined in trial order and summarised
    (:func:`stratbench.analysis.sweep.summarise`); the row adds the integrand's tail index,
    the labels, the layout's expected slope and log power, the Student-t interval of the mean
    at the config's ``confidence`` (:mod:`~stratbench.experiment.coverage_columns`), the
    coverage columns its ``coverage`` asks for, and the discrepancy columns of its
    ``quality``.

    Parameters
    ----------
    cell : Cell
        The cell.
    experiment : Experiment
        The validated config it belongs to.
    results : sequence of ShardResult
        The results of the cell's shards, in any order; their trial ranges must cover the
        config's trials exactly, each trial once.
    objects : CellObjects, optional
        The run's built objects (default: built afresh).

    Returns
    -------
    dict
        The row: the columns :data:`CELL_COLUMNS`, then the coverage columns (if any), then
        the discrepancy columns of
        :func:`~stratbench.experiment.discrepancy_columns.cell_discrepancies` (if any);
        ``seconds`` is the shards' summed time.

    Raises
    ------
    StratbenchValueError
        If the shards' trial ranges leave a gap, overlap, or do not add up to the trials.
    """
    objects = objects or CellObjects()
    results = sorted(results, key=lambda r: r.first)
    covered = [(r.first, r.count) for r in results]
    expected_first = [0] + [first + count for first, count in covered[:-1]]
    if [first for first, _ in covered] != expected_first or \
            sum(count for _, count in covered) != experiment.trials:
        raise StratbenchValueError(f"shards {covered} do not cover the {experiment.trials} trials of "
                         f"{cell.label}")
    estimates = torch.cat([r.trial.estimates for r in results])
    trial = dataclasses.replace(results[0].trial, estimates=estimates, trials=len(estimates),
                                seconds=sum(r.trial.seconds for r in results))
    f = objects.integrand(cell.integrand, cell.dim)
    sampler = objects.sampler(cell.layout)
    additive = bool(getattr(f, "additive", False))
    row = summarise(trial, smoothness=f.smoothness, n_requested=cell.n_requested)
    tail = objects.tail(cell, experiment.seed)
    row.update(tail_index=tail.index, tail_ci_low=tail.ci_low, tail_ci_high=tail.ci_high,
               tail_variance=tail.variance)
    row.update(cell=cell.id, integrand_label=cell.integrand.key, layout_label=cell.layout.key,
               warp_label=cell.warp.key, additive=additive,
               expected_slope=sampler.theory(f.smoothness, cell.dim, additive),
               log_power=sampler.log_power(f.smoothness, cell.dim, additive),
               technique=cell.technique.name, technique_label=cell.technique.key)
    row.update(interval_columns(estimates, row, experiment.confidence))
    row.update(coverage_columns(estimates, f.exact, experiment.coverage,
                                cell.seed(experiment.seed)))
    row.update(cell_discrepancies(sampler, cell.n, cell.dim, experiment.trials,
                                  cell.seed(experiment.seed), experiment.quality,
                                  experiment.dtype))
    if getattr(experiment, "image", None) is not None:
        row.update(screen_columns(trial))
    return row


def run_cell(cell: Cell, experiment: Experiment, objects: CellObjects | None = None) -> dict:
    """Run one cell in this process, as one shard of all its trials.

    Pure: no files are read or written.

    Parameters
    ----------
    cell : Cell
        The cell (see :func:`stratbench.experiment.expand_cells`).
    experiment : Experiment
        The validated config it belongs to.
    objects : CellObjects, optional
        Built objects to share with other cells (default: built afresh).

    Returns
    -------
    dict
        The cell's table row, as :func:`assemble_row` makes it.
    """
    objects = objects or CellObjects()
    results = [run_shard(shard) for shard in shards_of(cell, 0, experiment, objects)]
    row = assemble_row(cell, experiment, results, objects)
    row.pop(ERROR_IMAGE, None)
    return row
