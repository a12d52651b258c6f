"""Forming points against the speed of memory: nanoseconds per coordinate of one block of sets
formed the engine's way into a reused buffer, per layout and dtype, beside the write bound
(``fill_`` of the same buffer), the random-number bound (``uniform_`` into it) and peer
libraries forming the same sets; and where ``run_trials`` spends its time on a cheap
integrand (the breakdown). How each figure is measured is in the report text below.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
import pandas as pd
import torch

from .. import samplers
from ..core.streams import chunk_generators
from ..engine.trials import row_sums, run_trials
from ._measurement import grouped, layout_order, median, paired
from .part import Check, Part, Table
from .precision import DTYPES

FILE, BREAKDOWN = "generation.csv", "generation_breakdown.csv"
FILL, RAND = "bound:fill_", "bound:uniform_"
COLUMNS = ["case", "kind", "layout", "dtype", "dim", "n", "sets", "runs", "repeats",
           "in_place", "ns_per_coordinate", "ns_min", "ns_max", "vs_write", "vs_write_min",
           "vs_write_max", "vs_rng", "vs_rng_min", "vs_rng_max", "float32_speedup",
           "float32_speedup_min", "float32_speedup_max", "peer_of", "peer_vs_ours",
           "peer_vs_ours_min", "peer_vs_ours_max"]
BREAKDOWN_COLUMNS = ["layout", "dim", "n", "trials", "block", "units", "in_place",
                     "engine_ms", "engine_one_thread_ms", "streams_ms", "keys_ms",
                     "generation_ms", "integrand_ms", "reduction_ms", "other_ms",
                     "fresh_memory_ms", "generation_share"]
#: peer case -> the stratbench case it forms the same sets as (engine label)
PEER_OF = {"qmcpy:DigitalNetB2 LMS": "sobol", "qmcpy:Lattice": "lattice",
           "torch:SobolEngine": "sobol", "scipy:Sobol": "sobol", "scipy:Halton": "halton",
           "scipy:LatinHypercube": "latin_hypercube"}
NESTED, NESTED_OURS = "qmcpy:DigitalNetB2 NUS", "sobol_owen"


def cheap_sum(x: torch.Tensor) -> torch.Tensor:
    """The breakdown's integrand f(x) = sum_i x_i: its cost is one pass over the points.

    Parameters
    ----------
    x : torch.Tensor
        Points ``(..., dim)``.

    Returns
    -------
    torch.Tensor
        ``(...)``: the sum of each point's coordinates.
    """
    return x.sum(-1)


def _layouts(cfg) -> dict:
    """Label -> layout: every layout of ``cfg.layouts`` and every variant."""
    found = {name: samplers.get(name) for name in cfg.layouts}
    for label, entry in cfg.variants.items():
        found[label] = samplers.get(entry["name"], **{k: v for k, v in entry.items()
                                                      if k != "name"})
    return found


def _synchronize(device: torch.device) -> None:
    backend = getattr(torch, device.type, None) if device.type != "cpu" else None
    if hasattr(backend, "synchronize"):
        backend.synchronize()


def _former(sampler, n, dim, sets, seed, dtype, buffer, device=torch.device("cpu")):
    """A case: chunk 0 of ``sets`` sets formed as the engine forms a block, keys included,
    into ``buffer`` (the trials' streams are seeded once, outside the timing). An index-wise
    layout draws on ``device`` (``buffer`` lives there); another on the CPU, copied over."""
    draw = device if sampler.index_wise else torch.device("cpu")
    streams = chunk_generators(seed, range(sets), 0, draw)
    trials = range(sets)
    if buffer.device.type != draw.type:
        buffer = torch.empty(buffer.shape, dtype=buffer.dtype, device=draw)

    def case():
        keys = sampler.keys_of(n, dim, seed, trials, draw, streams)
        points = sampler.sample_chunk(n, dim, 0, keys, streams, dtype, out=buffer).to(device)
        _synchronize(device)
        return points
    return case


def _peers(cfg, seed, n_sobol) -> dict:
    """Peer case -> callable forming ``cfg.sets`` sets of the bench's shape (float64)."""
    dim, n, sets, rng = cfg.dim, cfg.n, cfg.sets, np.random.default_rng
    peers = {}
    if cfg.qmcpy:
        try:
            import qmcpy
        except ImportError:
            qmcpy = None
        if qmcpy is not None:
            def quiet(make):
                def case():
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        return make()
                return case
            peers["qmcpy:DigitalNetB2 LMS"] = quiet(lambda: qmcpy.DigitalNetB2(
                dim, replications=sets, randomize="LMS DS", seed=seed)(n_sobol))
            peers["qmcpy:Lattice"] = quiet(lambda: qmcpy.Lattice(
                dim, replications=sets, randomize="SHIFT", seed=seed)(n))
            peers[NESTED] = quiet(lambda: qmcpy.DigitalNetB2(
                dim, replications=cfg.nested_sets, randomize="NUS", seed=seed)(n_sobol))
    if cfg.torch_sobol:
        from torch.quasirandom import SobolEngine

        peers["torch:SobolEngine"] = lambda: [SobolEngine(dim, scramble=True, seed=seed + t).draw(
            n_sobol, dtype=torch.float64) for t in range(sets)]
    if cfg.scipy:
        from scipy.stats import qmc

        m = n_sobol.bit_length() - 1
        peers["scipy:Sobol"] = lambda: [qmc.Sobol(dim, scramble=True, rng=rng(seed + t))
                                        .random_base2(m) for t in range(sets)]
        peers["scipy:Halton"] = lambda: [qmc.Halton(dim, scramble=True, rng=rng(seed + t))
                                         .random(n) for t in range(sets)]
        peers["scipy:LatinHypercube"] = lambda: [qmc.LatinHypercube(dim, rng=rng(seed + t))
                                                 .random(n) for t in range(sets)]
    return peers


def _spread(values) -> tuple[float, float, float]:
    return (median(values), float(min(values)), float(max(values))) if values else \
        (math.nan,) * 3


def _generation(cfg, context) -> pd.DataFrame:
    dim, sets, seed = cfg.dim, cfg.sets, context.seed
    layouts = _layouts(cfg)
    used = {label: layout.round_n(cfg.n, dim) for label, layout in layouts.items()}
    points = {label: layouts[label].chunk_points(used[label], dim) for label in layouts}
    width = max(points.values())
    device = context.device
    flat = {bits: torch.empty(sets * width * dim, dtype=DTYPES[bits], device=device)
            for bits in cfg.dtypes}
    buffers = {bits: lambda size, bits=bits: flat[bits][:sets * size * dim].view(sets, size, dim)
               for bits in cfg.dtypes}
    bound = torch.Generator(device=device).manual_seed(seed)
    cases, groups, meta = {}, [], {}
    for bits, buffer in buffers.items():
        view = buffer(cfg.n)
        cases[(FILL, bits)] = lambda view=view: (view.fill_(0.5), _synchronize(device))
        cases[(RAND, bits)] = lambda view=view: (view.uniform_(generator=bound),
                                                 _synchronize(device))
        meta[(FILL, bits)] = meta[(RAND, bits)] = cfg.n
    peers = _peers(cfg, seed, used.get("sobol", samplers.get("sobol").round_n(cfg.n, dim)))
    nested = peers.pop(NESTED, None)
    for label, layout in layouts.items():
        members, pairs = [], []
        for bits, buffer in buffers.items():
            key = (label, bits)
            view = buffer(points[label])
            cases[key] = _former(layout, used[label], dim, sets, seed, DTYPES[bits], view,
                                 device)
            meta[key] = points[label]
            members += [(FILL, bits), key, (RAND, bits)]
            pairs += [(key, (FILL, bits)), (key, (RAND, bits))]
        if {"float64", "float32"} <= set(buffers):
            pairs.append(((label, "float64"), (label, "float32")))
        for peer, of in PEER_OF.items():
            if of == label and peer in peers and "float64" in buffers:
                cases[(peer, "float64")], meta[(peer, "float64")] = peers[peer], cfg.n
                members.append((peer, "float64"))
                pairs.append(((peer, "float64"), (label, "float64")))
        groups.append((members, pairs))
    runs_times: dict = {key: [] for key in cases}
    runs_ratios: dict = {}
    for run in range(cfg.runs):
        context.say(f"generation: run {run + 1} of {cfg.runs}")
        times, ratios = grouped(cases, groups, cfg.repeats, warmup=1 if run == 0 else 0)
        for key, values in times.items():
            runs_times[key].append(median(values))
        for pair, values in ratios.items():
            runs_ratios.setdefault(pair, []).append(median(values))
    nested_rows = _nested(cfg, context, layouts, used, nested) if nested else []
    rows = []
    for key, seconds in runs_times.items():
        name, bits = key
        coordinates = sets * meta[key] * dim
        kind = "bound" if name in (FILL, RAND) else "peer" if name in PEER_OF else "layout"
        ns = _spread([s / coordinates * 1e9 for s in seconds])
        write = _spread(runs_ratios.get((key, (FILL, bits)), []))
        rng = _spread(runs_ratios.get((key, (RAND, bits)), []))
        speed = _spread(runs_ratios.get(((name, "float64"), (name, "float32")), [])
                        if bits == "float32" else [])
        peer_of = PEER_OF.get(name)
        versus = _spread([r for r in runs_ratios.get((key, (peer_of, "float64")), [])])
        rows.append({
            "case": name, "kind": kind, "layout": name if kind == "layout" else None,
            "dtype": bits, "dim": dim, "n": used.get(name, cfg.n), "sets": sets,
            "runs": cfg.runs, "repeats": cfg.repeats,
            "in_place": layouts[name].forms_in_place if kind == "layout" else None,
            "ns_per_coordinate": ns[0], "ns_min": ns[1], "ns_max": ns[2],
            "vs_write": write[0], "vs_write_min": write[1], "vs_write_max": write[2],
            "vs_rng": rng[0], "vs_rng_min": rng[1], "vs_rng_max": rng[2],
            "float32_speedup": speed[0], "float32_speedup_min": speed[1],
            "float32_speedup_max": speed[2], "peer_of": peer_of, "peer_vs_ours": versus[0],
            "peer_vs_ours_min": versus[1], "peer_vs_ours_max": versus[2]})
    return pd.DataFrame(rows + nested_rows, columns=COLUMNS)


def _nested(cfg, context, layouts, used, nested) -> list[dict]:
    """QMCPy's nested uniform scramble against sobol's (owen) on ``nested_sets`` sets: one
    back-to-back pair per run (QMCPy's takes seconds per set)."""
    if NESTED_OURS not in layouts:
        return []
    sets, dim = cfg.nested_sets, cfg.dim
    buffer = torch.empty(sets, used[NESTED_OURS], dim, dtype=torch.float64,
                         device=context.device)
    ours = _former(layouts[NESTED_OURS], used[NESTED_OURS], dim, sets, context.seed,
                   torch.float64, buffer, context.device)
    per_run, seconds = [], []
    for run in range(cfg.runs):
        context.say(f"generation: nested uniform scramble, run {run + 1} of {cfg.runs}")
        times, ratios = paired({"theirs": nested, "ours": ours}, [("theirs", "ours")], 1,
                               warmup=1 if run == 0 else 0)
        per_run.append(median(ratios[("theirs", "ours")]))
        seconds.append(median(times["theirs"]))
    coordinates = sets * used[NESTED_OURS] * dim
    ns, versus = _spread([s / coordinates * 1e9 for s in seconds]), _spread(per_run)
    return [{"case": NESTED, "kind": "peer", "layout": None, "dtype": "float64", "dim": dim,
             "n": used[NESTED_OURS], "sets": sets, "runs": cfg.runs, "repeats": 1,
             "ns_per_coordinate": ns[0], "ns_min": ns[1], "ns_max": ns[2],
             "peer_of": NESTED_OURS, "peer_vs_ours": versus[0], "peer_vs_ours_min": versus[1],
             "peer_vs_ours_max": versus[2]}]


def _stages(layout, n, dim, trials, seed, block) -> dict[str, float]:
    """The engine's unit loop on one thread, each stage timed on its own (seconds summed over
    the units): seeding the streams, the keys, forming into the reused buffer, f, the float64
    reduction; and what a fresh buffer per unit would add (allocating and first touching)."""
    clock = time.perf_counter
    total = dict.fromkeys(("streams", "keys", "generation", "integrand", "reduction",
                           "fresh_memory"), 0.0)
    chunk = layout.chunk_points(n, dim)
    buffer = torch.empty(block * chunk * dim, dtype=torch.float64)
    for first in range(0, trials, block):
        sets = min(block, trials - first)
        indices = range(first, first + sets)
        for c in range(layout.chunk_count(n, dim)):
            size = min(n, (c + 1) * chunk) - c * chunk
            t0 = clock()
            streams = chunk_generators(seed, indices, c)
            t1 = clock()
            keys = layout.keys_of(n, dim, seed, indices, "cpu", streams if c == 0 else None)
            t2 = clock()
            out = buffer[:sets * size * dim].view(sets, size, dim) if layout.forms_in_place \
                else None
            u = layout.sample_chunk(n, dim, c, keys, streams, torch.float64, out=out)
            t3 = clock()
            values = cheap_sum(u)
            t4 = clock()
            values = values.to(torch.float64)
            shift = values[:, :1]
            sums = row_sums(values - shift)
            bool(torch.isfinite(sums).all())
            (shift[:, 0] + sums / values.shape[1]).cpu()
            t5 = clock()
            torch.empty(sets, size, dim, dtype=torch.float64).fill_(0.0)
            t6 = clock()
            for name, seconds in zip(total, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4,
                                              t6 - t5)):
                total[name] += seconds
    return total


def _breakdown(cfg, context) -> pd.DataFrame:
    dim, trials, seed, rows = cfg.dim, cfg.sets, context.seed, []
    threads = torch.get_num_threads()
    for label, layout in _layouts(cfg).items():
        if label not in cfg.breakdown_layouts and cfg.breakdown_layouts != ["all"]:
            continue
        n = layout.round_n(cfg.n, dim)
        context.say(f"generation: breakdown, {label}")

        def engine(layout=layout, n=n):
            return run_trials(cheap_sum, layout, dim=dim, n=n, trials=trials, seed=seed,
                              device=context.device)
        result = engine()
        many, one, stages = [], [], []
        try:
            for _ in range(cfg.breakdown_repeats):
                many.append(engine().seconds)
                torch.set_num_threads(1)
                one.append(engine().seconds)
                if context.device.type == "cpu":  # the replay times the CPU's unit loop
                    stages.append(_stages(layout, n, dim, trials, seed, result.block))
                torch.set_num_threads(threads)
        finally:
            torch.set_num_threads(threads)
        stage = {name: median([s[name] for s in stages]) if stages else math.nan
                 for name in ("streams", "keys", "generation", "integrand", "reduction",
                              "fresh_memory")}
        timed = sum(stage[name] for name in ("streams", "keys", "generation", "integrand",
                                             "reduction"))
        rows.append({"layout": label, "dim": dim, "n": n, "trials": trials,
                     "block": result.block, "units": result.chunks * -(-trials // result.block),
                     "in_place": layout.forms_in_place, "engine_ms": median(many) * 1e3,
                     "engine_one_thread_ms": median(one) * 1e3,
                     **{f"{name}_ms": value * 1e3 for name, value in stage.items()},
                     "other_ms": (median(one) - timed) * 1e3,
                     "generation_share": stage["generation"] / median(one)})
    return pd.DataFrame(rows, columns=BREAKDOWN_COLUMNS)


def _measure(cfg, context) -> dict:
    return {FILE: _generation(cfg, context), BREAKDOWN: _breakdown(cfg, context)}


def _row(table: pd.DataFrame, case: str, bits: str = "float64"):
    rows = table[(table["case"] == case) & (table["dtype"] == bits)]
    return rows.iloc[0] if len(rows) else None


def _judged(row, column: str, op: str) -> tuple[float, str]:
    """The worst of the runs for the rule (max for <=, min for >=), with the median and the
    range in the note."""
    if row is None or f"{column}_max" not in row:
        return math.nan, ""
    worst = row[f"{column}_max"] if op == "<=" else row[f"{column}_min"]
    return float(worst), (f"worst of {int(row['runs'])} runs; median {row[column]:.3g}, "
                          f"range {row[f'{column}_min']:.3g}-{row[f'{column}_max']:.3g}")


def _targets(stored, limits) -> list[Check]:
    if FILE not in stored:
        return []
    table, checks = stored[FILE], []
    for key, column, bound in (("generation_vs_write", "vs_write", "write bound (fill_)"),
                               ("generation_vs_rng", "vs_rng", "random-number bound")):
        for label, limit in limits[key].items():
            for bits in ("float64", "float32"):
                measured, note = _judged(_row(table, label, bits), column, "<=")
                checks.append(Check(f"forming {label} ({bits}) / {bound}", measured, "<=",
                                    limit, note=note))
    for peer, limit in ((p, limits["generation_vs_qmcpy"]) for p in
                        ("qmcpy:DigitalNetB2 LMS", "qmcpy:Lattice")):
        measured, note = _judged(_row(table, peer), "peer_vs_ours", ">=")
        checks.append(Check(f"{peer} / forming {PEER_OF[peer]}", measured, ">=", limit,
                            "faster than QMCPy with replications", note))
    measured, note = _judged(_row(table, NESTED), "peer_vs_ours", ">=")
    checks.append(Check(f"{NESTED} / forming {NESTED_OURS}", measured, ">=",
                        limits["nested_vs_qmcpy"], "nested uniform scramble", note))
    speedups = table[(table["kind"] == "layout") & (table["dtype"] == "float32")]
    wanted = limits["float32_generation_speedup"]
    for row in speedups.itertuples():
        limit = wanted.get(row.case, limits["float32_not_slower"])
        measured, note = _judged(speedups.loc[row.Index], "float32_speedup", ">=")
        checks.append(Check(f"float32 speedup forming {row.case}", measured, ">=", limit,
                            "" if row.case in wanted else "never slower", note))
    return checks


def _view(table: pd.DataFrame) -> pd.DataFrame:
    """One row per case, float64 and float32 side by side: layouts in registration order,
    then peers and bounds."""
    wide = table.pivot_table(index="case", columns="dtype", aggfunc="first",
                             values=["ns_per_coordinate", "vs_write", "vs_rng",
                                     "float32_speedup", "peer_vs_ours"], dropna=False)
    wide.columns = [f"{value}_{bits}" for value, bits in wide.columns]
    kinds = table.drop_duplicates("case").set_index("case")
    order = layout_order(kinds.index[kinds["kind"] == "layout"])
    order += [c for c in kinds.index if c not in order and kinds.loc[c, "kind"] == "peer"]
    order += [c for c in kinds.index if c not in order]
    wide = wide.reindex(order)
    wide["range64"] = [_range(table, case, "float64") for case in order]
    wide["range32"] = [_range(table, case, "float32") for case in order]
    wide["peer_of"] = kinds.loc[order, "peer_of"].values
    return wide.reset_index()


def _range(table, case, bits) -> str:
    row = _row(table, case, bits)
    if row is None or pd.isna(row["ns_min"]):
        return ""
    return f"{row['ns_min']:.2f}-{row['ns_max']:.2f}"


PART = Part("generation", "Forming points against memory", (FILE, BREAKDOWN), _measure, (
    Table(FILE, lambda t, c: (
        f"Nanoseconds per coordinate of forming one block of {int(t['sets'].iloc[0])} sets x "
        f"n {int(t['n'].iloc[0])} x dim {int(t['dim'].iloc[0])} the engine's way (each set's "
        "keys from its trial's stream, then `sample_chunk(..., out=buffer)` into a buffer "
        "reused from call to call; the streams are seeded outside the timing, see the "
        "breakdown), on the torch threads of the run. `bound:fill_` is the write bound "
        "(`fill_` of the same buffer), `bound:uniform_` the random-number bound (`uniform_` "
        "into it). Peers form the same sets their own way, float64 only, into memory of their "
        "own: scipy.stats.qmc and torch's SobolEngine a new seeded engine per set, QMCPy all "
        "sets in one call with `replications`; QMCPy's nested uniform scramble on "
        f"{int(t.loc[t['case'] == NESTED, 'sets'].iloc[0]) if (t['case'] == NESTED).any() else 0}"
        " sets against sobol (owen) on as many. Every case of a layout runs back to back "
        "beside both bounds (and its peers) in each repeat; a ratio is the median over "
        f"{int(t['repeats'].iloc[0])} repeats within a run, and the figure shown the median "
        f"over {int(t['runs'].iloc[0])} runs (`range`: the fastest and slowest run's ns). "
        "`peer / ours` above 1: stratbench is faster; `f32 speedup`: seconds(float64) / "
        "seconds(float32)."),
        {"case": "case", "ns_per_coordinate_float64": "ns f64", "range64": "range f64",
         "vs_write_float64": "vs write f64", "vs_rng_float64": "vs rng f64",
         "ns_per_coordinate_float32": "ns f32", "range32": "range f32",
         "vs_write_float32": "vs write f32", "vs_rng_float32": "vs rng f32",
         "float32_speedup_float32": "f32 speedup", "peer_of": "peer of",
         "peer_vs_ours_float64": "peer / ours"}, _view),
    Table(BREAKDOWN, lambda t, c: (
        f"Where `run_trials` of f(x) = sum x_i spends its time ({int(t['trials'].iloc[0])} "
        f"trials, dim {int(t['dim'].iloc[0])}, float64): `engine` is the call on the run's "
        "threads, `1 thread` on one; the stages are the engine's unit loop replayed on one "
        "thread in the same run, each timed on its own and summed over the units: seeding the "
        "trials' streams, the keys, forming into the reused buffer, f, the reduction (float64 "
        "row sums, the finiteness check, the copy out); `other` is the one-thread call less "
        "those (planning, threads, tables); `fresh memory` what allocating and first touching "
        "a new buffer per unit would add (what the reused buffer saves); the replay runs on "
        "the CPU only."),
        {"layout": "layout", "block": "block", "units": "units", "in_place": "in place",
         "engine_ms": "engine ms", "engine_one_thread_ms": "1 thread ms",
         "streams_ms": "streams", "keys_ms": "keys", "generation_ms": "generation",
         "integrand_ms": "integrand", "reduction_ms": "reduction", "other_ms": "other",
         "fresh_memory_ms": "fresh memory", "generation_share": "generation share"})),
    _targets, on_device=True)
