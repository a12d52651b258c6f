"""The techniques section of report.md: which technique pays on which layout, and why.

A function of the cells table only; a table whose cells are all plain gets no section.
"""

from __future__ import annotations

import math

import pandas as pd

from .. import techniques as _techniques
from ..analysis.group_fits import PLAIN_TECHNIQUE, with_techniques
from .formatting import frame_table

#: what a cell's efficiency is, stated once
EFFICIENCY_RULE = "efficiency = 1 / (variance × seconds per trial)"


def technique_table(cells: pd.DataFrame) -> pd.DataFrame:
    """Tabulate each technique's variance and efficiency against plain on the same layout.

    Each technique's group is compared at the largest n it shares with the plain group of
    the same integrand, dim, layout and warp (a technique may admit other counts than the
    layout: antithetic needs n/2 admissible); without a shared n, at each one's largest n.

    Parameters
    ----------
    cells : pandas.DataFrame
        The cells table (``technique_label`` and ``technique`` columns where stored).

    Returns
    -------
    pandas.DataFrame
        One row per integrand x dim x layout x warp x technique: ``integrand_label``,
        ``dim``, ``layout_label``, ``sampler``, ``warp_label``, ``technique``,
        ``technique_label``, ``n``, ``n_plain``, ``variance``, ``efficiency`` (1 / (variance x
        seconds per trial)), ``variance_vs_plain`` (plain's variance over the technique's)
        and ``vs_plain`` (the efficiency over plain's); the ratios are NaN without a plain
        group.
    """
    cells = with_techniques(cells)
    keys = ["integrand_label", "dim", "layout_label", "warp_label"]
    product = cells["variance"] * cells["seconds_per_trial"]
    cells = cells.assign(efficiency=(1.0 / product).where(product > 0, math.inf))
    plain = {k: g for k, g in cells[cells["technique_label"] == PLAIN_TECHNIQUE]
             .groupby(keys, sort=False)}
    rows = []
    for (*key, label), group in cells.groupby(keys + ["technique_label"], sort=False):
        base = plain.get(tuple(key))
        shared = sorted(set(group["n"]) & set(base["n"])) if base is not None else []
        n = shared[-1] if shared else int(group["n"].max())
        row = group[group["n"] == n].iloc[0]
        out = {**dict(zip(keys, key)), "sampler": row["sampler"], "technique": row["technique"],
               "technique_label": label, "n": n, "variance": row["variance"],
               "efficiency": row["efficiency"], "n_plain": math.nan,
               "variance_vs_plain": math.nan, "vs_plain": math.nan}
        if base is not None:
            other = base[base["n"] == (n if shared else base["n"].max())].iloc[0]
            out.update(n_plain=int(other["n"]),
                       variance_vs_plain=_ratio(other["variance"], row["variance"]),
                       vs_plain=_ratio(row["efficiency"], other["efficiency"]))
        rows.append(out)
    return pd.DataFrame(rows)


def _ratio(top: float, bottom: float) -> float:
    if bottom == 0:
        return math.inf if top > 0 else math.nan
    return top / bottom


def _sig(value) -> str:
    if isinstance(value, float) and math.isinf(value):
        return "∞"
    return f"{value:.3g}" if isinstance(value, (int, float)) and math.isfinite(value) else "—"


def technique_section(cells: pd.DataFrame) -> list[str]:
    """The markdown lines of the techniques section (none if every cell is plain).

    Parameters
    ----------
    cells : pandas.DataFrame
        The cells table.

    Returns
    -------
    list of str
        A heading, the rule, a table of efficiency ratios against plain (rows: integrand,
        dim and layout; columns: techniques), and the composition notes of each technique
        with each layout, each with its measured median ratio.
    """
    cells = with_techniques(cells)
    if (cells["technique_label"] == PLAIN_TECHNIQUE).all():
        return []
    table = technique_table(cells)
    order = [label for label in dict.fromkeys(table["technique_label"])
             if label != PLAIN_TECHNIQUE]
    rows = []
    for key, group in table.groupby(["integrand_label", "dim", "layout_label", "warp_label"],
                                    sort=False):
        by = group.set_index("technique_label")
        row = {"integrand": key[0], "dim": int(key[1]), "layout": key[2]}
        for label in order:
            if label not in by.index:
                row[label] = "—"
                continue
            t = by.loc[label]
            plain_n = "—" if not math.isfinite(t["n_plain"]) else str(int(t["n_plain"]))
            same = "" if t["n"] == t["n_plain"] else f" (N {int(t['n'])} vs {plain_n})"
            row[label] = f"{_sig(t['variance_vs_plain'])} / {_sig(t['vs_plain'])}{same}"
        rows.append(row)
    lines = ["## Techniques: which combinations pay", "",
             "Each entry: plain's variance over the technique's / the technique's efficiency "
             f"over plain's ({EFFICIENCY_RULE}), on the same integrand, dim, layout and warp, "
             "at the largest N both ran (else each one's largest, shown). Above 1 the "
             "technique pays. Every technique spends the same n integrand evaluations per "
             "trial; seconds include its own work (reflections, control functions, the other "
             "warps' densities), and at these small N they are mostly fixed costs per call.",
             "", frame_table(pd.DataFrame(rows)), "",
             "### Which combinations compose, and why", ""]
    names = table.drop_duplicates("technique_label")[["technique_label", "technique"]]
    for _, entry in names.iterrows():
        if entry["technique"] == PLAIN_TECHNIQUE or entry["technique"] not in _techniques.registry:
            continue
        technique = _techniques.lookup(entry["technique"])
        mine = table[table["technique_label"] == entry["technique_label"]]
        for sampler, group in mine.groupby("sampler", sort=False):
            variance = group["variance_vs_plain"].median()
            ratio = group["vs_plain"].median()
            verdict = ("pays" if ratio > 1 else "costs") if math.isfinite(ratio) else "—"
            lines.append(f"- **{entry['technique_label']} on {sampler}**: median variance "
                         f"× {_sig(variance)}, efficiency × {_sig(ratio)} ({verdict}). "
                         f"{_composition(technique, sampler)}".rstrip())
    lines.append("")
    return lines


def _composition(cls, sampler: str) -> str:
    """The class's composition note without building it (its parameters may be required)."""
    note = cls.composition(cls.__new__(cls), sampler)
    return f"{note[0].upper()}{note[1:]}." if note else ""
