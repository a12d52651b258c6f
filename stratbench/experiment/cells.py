"""Cells: what an experiment computes, one integrand x dim x layout x warp x technique x n each.

A cell runs ``trials`` trials with its own seed ``derive_seed(seed, integrand, layout, warp,
dim, n)`` (labels, not positions; a technique other than ``plain`` joins the labels), so a cell's numbers do not depend on which other cells the
config has, on their order, or on whether the run was interrupted and resumed. Running a
cell's trials is :mod:`.shards`' business, its table row :mod:`.rows`'.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any

from .. import integrands as _integrands
from .. import samplers as _samplers
from .. import techniques as _techniques
from .. import warps as _warps
from ..analysis.tails import integrand_tail
from ..core.streams import derive_seed
from .config import DEFAULT_TECHNIQUE, DEFAULT_WARP, Entry, Experiment, IntegrandEntry, resolve_ns

#: the technique entry of a cell that names none
PLAIN = Entry(name=DEFAULT_TECHNIQUE)


@dataclass(frozen=True)
class Cell:
    """One integrand x dim x layout x warp x technique x n of an experiment.

    Made by :func:`expand_cells`. The cell is named by :attr:`key` (labels, dim and n), never
    by its position in the config.

    Attributes
    ----------
    integrand : IntegrandEntry
        The integrand's config entry.
    layout : Entry
        The layout's (sampler's) config entry.
    warp : Entry
        The warp's config entry (``DEFAULT_WARP`` for the integrand domain's uniform warp).
    dim : int
        Dimension the integrand runs in.
    n : int
        Points per trial: an admissible count of the layout in ``dim``.
    n_requested : int
        The count the config asked for, before a range was rounded to the layout's
        admissible counts (equal to ``n`` for an explicit list).
    technique : Entry
        The technique's config entry (``plain`` by default).
    """

    integrand: IntegrandEntry
    layout: Entry
    warp: Entry
    dim: int
    n: int
    n_requested: int
    technique: Entry = PLAIN

    @property
    def plain(self) -> bool:
        """Whether the cell runs the plain estimate (then its key and seed are those of a
        config without techniques)."""
        return self.technique.key == DEFAULT_TECHNIQUE

    @property
    def key(self) -> dict[str, Any]:
        """What names the cell: labels, dim and n (and the technique's label, unless
        ``plain``)."""
        key = {"integrand": self.integrand.key, "layout": self.layout.key,
               "warp": self.warp.key, "dim": self.dim, "n": self.n}
        if not self.plain:
            key["technique"] = self.technique.key
        return key

    @property
    def id(self) -> str:
        """A short stable hash of :attr:`key` (the cell's file name)."""
        text = json.dumps(self.key, sort_keys=True)
        return hashlib.blake2b(text.encode(), digest_size=8).hexdigest()

    @property
    def label(self) -> str:
        """The cell in words, for messages."""
        technique = "" if self.plain else f", {self.technique.key}"
        return (f"cell {self.id} ({self.integrand.key}, dim {self.dim}, {self.layout.key}, "
                f"{self.warp.key}{technique}, n {self.n})")

    def seed(self, experiment_seed: int) -> int:
        """Derive the cell's seed from the experiment's.

        Parameters
        ----------
        experiment_seed : int
            The config's ``seed``.

        Returns
        -------
        int
            ``derive_seed(experiment_seed, integrand, layout, warp, dim, n)`` of the cell's
            labels (the technique's label last, unless ``plain``): a function of the
            experiment seed and the cell's key only, so it does not change with the other
            cells of the config or their order.
        """
        key = self.key
        labels = (key["integrand"], key["layout"], key["warp"], self.dim, self.n)
        if not self.plain:
            labels += (key["technique"],)
        return derive_seed(experiment_seed, *labels)


def _sampler(entry: Entry):
    return _samplers.get(entry.name, **entry.params)


def expand_cells(experiment: Experiment) -> list[Cell]:
    """List every cell of an experiment.

    A ``{min, max, count}`` range is resolved per layout and dim to admissible n
    (deduplicated); an explicit list is used as is (validation checked it is admissible).

    Parameters
    ----------
    experiment : Experiment
        A validated config.

    Returns
    -------
    list of Cell
        Integrand-major, then dim, layout, technique and warp, with n fastest (increasing).
    """
    cells = []
    for integrand in experiment.integrands:
        for dim in experiment.dims_of(integrand):
            for layout in experiment.layouts:
                sampler = _sampler(layout)
                for entry in experiment.techniques:
                    technique = _techniques.get(entry.name, **entry.params)
                    pairs = resolve_ns(experiment.ns_for(dim), sampler, dim, technique)
                    for warp in experiment.warps_of(integrand):
                        cells += [Cell(integrand, layout, warp, dim, n, requested, entry)
                                  for requested, n in pairs]
    return cells


def resolved_ns(cells: list[Cell]) -> dict[str, dict[str, list[int]]]:
    """Tabulate the sample counts the cells use, per layout and dim, for the manifest.

    Parameters
    ----------
    cells : list of Cell
        The cells of a run (:func:`expand_cells`).

    Returns
    -------
    dict of str to dict of str to list of int
        Layout label (``layout + technique`` for a technique other than ``plain``) -> dim
        (as a string, as JSON writes it) -> the distinct n used, in the order the cells
        first use them.
    """
    table: dict[str, dict[str, list[int]]] = {}
    for cell in cells:
        name = cell.layout.key if cell.plain else f"{cell.layout.key} + {cell.technique.key}"
        ns = table.setdefault(name, {}).setdefault(str(cell.dim), [])
        if cell.n not in ns:
            ns.append(cell.n)
    return table


class CellObjects:
    """Integrands, samplers, warps and tail estimates of an experiment, each built once.

    Each object is built on first use and kept, keyed by the entries' labels (and the dim),
    so the cells of a run share them.
    """

    def __init__(self):
        self._cache: dict[tuple, Any] = {}

    def _get(self, key: tuple, make):
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def integrand(self, entry: IntegrandEntry, dim: int):
        """Give the integrand of a config entry in a dimension.

        Parameters
        ----------
        entry : IntegrandEntry
            The integrand's config entry (name and parameters).
        dim : int
            Dimension of the integrand.

        Returns
        -------
        Integrand
            ``stratbench.integrands.get(entry.name, dim=dim, **entry.params)``, built once.
        """
        return self._get(("i", entry.key, dim),
                         lambda: _integrands.get(entry.name, dim=dim, **entry.params))

    def sampler(self, entry: Entry):
        """Give the layout of a config entry.

        Parameters
        ----------
        entry : Entry
            The layout's config entry (name and parameters).

        Returns
        -------
        Sampler
            ``stratbench.samplers.get(entry.name, **entry.params)``, built once.
        """
        return self._get(("s", entry.key), lambda: _sampler(entry))

    def technique(self, entry: Entry):
        """Give the technique of a config entry.

        Parameters
        ----------
        entry : Entry
            The technique's config entry (name and parameters).

        Returns
        -------
        Technique
            ``stratbench.techniques.get(entry.name, **entry.params)``, built once.
        """
        return self._get(("q", entry.key), lambda: _techniques.get(entry.name, **entry.params))

    def warp(self, integrand: IntegrandEntry, entry: Entry):
        """Give the warp of a config entry, as the integrand's cells use it.

        Parameters
        ----------
        integrand : IntegrandEntry
            The integrand the warp runs with (warps are kept per integrand and warp label).
        entry : Entry
            The warp's config entry.

        Returns
        -------
        Warp or None
            ``stratbench.warps.get(entry.name, **entry.params)``, built once; None for
            ``DEFAULT_WARP`` (the engine then uses the integrand domain's uniform warp).
        """
        if entry.name == DEFAULT_WARP:
            return None
        return self._get(("w", integrand.key, entry.key),
                         lambda: _warps.get(entry.name, **entry.params))

    def tail(self, cell: Cell, seed: int):
        """Estimate the tail index of the cell's weighted integrand, once per group.

        Parameters
        ----------
        cell : Cell
            The cell; its integrand, warp and dim choose the estimate (cells that differ in
            layout or n share it).
        seed : int
            Seed of the estimate's samples (the experiment's seed).

        Returns
        -------
        TailEstimate
            :func:`stratbench.analysis.tails.integrand_tail` of f(T(u)) / p(T(u)), with T the
            warp and p its density.
        """
        f = self.integrand(cell.integrand, cell.dim)
        warp = self.warp(cell.integrand, cell.warp)
        return self._get(("t", cell.integrand.key, cell.warp.key, cell.dim),
                         lambda: integrand_tail(f, dim=cell.dim, warp=warp, seed=seed))
