"""Reports: slope fits per group, the halving table, speed against error, and report.md.

Everything here is a function of the stored tables (``cells.csv``, ``manifest.json``), so
``stratbench report DIR`` recomputes the fits, the report and the plots without running
anything. The expected slope of a warped integrand uses the integrand's own smoothness class
(a smooth warp of a smooth integrand keeps it smooth; a warp that makes f/p constant gives
zero variance, reported as such).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from . import samplers as _samplers
from .analysis import expected_slope, fit_convergence, fit_power_law, halving_factor, verdict
from .config import DEFAULT_WARP
from .errors import StratbenchValueError
from .results import FITS_CSV, PLOTS_DIR, REPORT, ResultDir, atomic_write_text, write_table
from .streams import derive_seed

#: the seed text's samples-to-halve-the-variance for smooth integrands under jittered
#: sampling, d = 1..6, and for plain Monte Carlo
SEED_HALVING = {1: 1.26, 2: 1.41, 3: 1.52, 4: 1.59, 5: 1.64, 6: 1.68}
SEED_HALVING_PLAIN_MC = 2.00
HEAVY_TAIL_VERDICT = "infinite variance: no slope"
ZERO_VARIANCE_VERDICT = "zero variance (exact)"
TOO_FEW_VERDICT = "too few n"
#: fewest distinct n a slope is fitted to
MIN_POINTS = 3
GROUP = ["integrand_label", "dim", "layout_label", "warp_label"]
FIT_COLUMNS = [
    "integrand", "integrand_label", "dim", "layout", "layout_label", "warp", "warp_label",
    "smoothness", "points", "n_min", "n_max", "slope", "stderr", "ci_low", "ci_high",
    "confidence", "expected", "verdict", "halving_factor", "fitted_halving_factor",
    "asymptotic_slope", "asymptotic_stderr", "asymptotic_ci_low", "asymptotic_ci_high",
    "asymptotic_n_min", "asymptotic_n_max", "asymptotic_verdict", "pre_asymptotic",
    "cost_exponent", "max_share", "tail_index", "tail_variance",
]
#: pixel-coverage picture: n = M^2 dots into M x M pixels, averaged over this many point sets
PIXELS_M, PIXELS_TRIALS = 16, 200


def heavy_tail(group: pd.DataFrame) -> bool:
    """Whether the group's variance is infinite, so that no slope means anything.

    The rule (one place): the tail index of h = f(T(u)) / p(T(u)) (Hill's estimator,
    :func:`stratbench.analysis.integrand_tail`, stored per cell) has its whole
    1 - 1e-4 interval below 2. Heavy-tailed *estimates* of a finite variance (a few bad
    scrambles of a Sobol' set, say: large ``max_share``) are not this; they only widen the
    variance's standard error, which the fit's weights already carry.
    """
    return "tail_variance" in group and bool((group["tail_variance"] == "infinite").any())


def zero_variance(group: pd.DataFrame) -> bool:
    """Whether the estimates agree to about 12 digits in every row (e.g. p proportional to f):
    no slope can be fitted to rounding noise.
    """
    scale = np.maximum(group["mean"].abs(), 1e-300)
    return bool((np.sqrt(group["variance"].clip(lower=0)) <= 1e-12 * scale).all())


def _nan_fit(prefix: str = "") -> dict:
    keys = ["slope", "stderr", "ci_low", "ci_high", "n_min", "n_max"]
    return {f"{prefix}{k}": math.nan for k in keys}


def _fit_columns(fit, prefix: str = "") -> dict:
    return {f"{prefix}slope": fit.slope, f"{prefix}stderr": fit.stderr,
            f"{prefix}ci_low": fit.ci_low, f"{prefix}ci_high": fit.ci_high,
            f"{prefix}n_min": fit.n_min, f"{prefix}n_max": fit.n_max}


def fit_group(group: pd.DataFrame) -> dict:
    """The fits row of one integrand x dim x layout x warp group of cells.

    Two fits of log variance on log n (:func:`stratbench.fit_convergence`, weighted by the
    variances' standard errors): over every n, and over the asymptotic window; the verdict
    compares each interval with the expected slope. The cost exponent is the slope of
    seconds against n.
    """
    group = group.sort_values("n")
    first = group.iloc[0]
    dim = int(first["dim"])
    expected = expected_slope(first["sampler"], first["smoothness"], dim,
                              additive=bool(first["additive"]),
                              block_size=int(first["block_size"]))
    row = {
        "integrand": first["integrand"], "integrand_label": first["integrand_label"],
        "dim": dim, "layout": first["sampler"], "layout_label": first["layout_label"],
        "warp": first["warp"], "warp_label": first["warp_label"],
        "smoothness": first["smoothness"], "points": int(group["n"].nunique()),
        "confidence": 0.95, "expected": expected, "halving_factor": halving_factor(expected),
        "max_share": float(group["max_share"].max()),
        "tail_index": float(first["tail_index"]) if "tail_index" in group else math.nan,
        "tail_variance": first["tail_variance"] if "tail_variance" in group else None,
        **_nan_fit(), **_nan_fit("asymptotic_"),
        "n_min": int(group["n"].min()), "n_max": int(group["n"].max()),
    }
    ns, var, se = group["n"].to_numpy(), group["variance"].to_numpy(), \
        group["variance_stderr"].to_numpy()
    if row["points"] < MIN_POINTS:
        return {**row, "verdict": TOO_FEW_VERDICT, "asymptotic_verdict": TOO_FEW_VERDICT}
    if zero_variance(group):
        return {**row, "verdict": ZERO_VARIANCE_VERDICT,
                "asymptotic_verdict": ZERO_VARIANCE_VERDICT}
    try:
        whole = fit_convergence(ns, var, se)
        tail = fit_convergence(ns, var, se, window="asymptotic")
    except StratbenchValueError as exc:
        return {**row, "verdict": f"no fit: {exc}", "asymptotic_verdict": f"no fit: {exc}"}
    row.update(_fit_columns(whole), **_fit_columns(tail, "asymptotic_"),
               confidence=whole.confidence, verdict=verdict(whole, expected),
               asymptotic_verdict=verdict(tail, expected),
               fitted_halving_factor=halving_factor(whole.slope),
               pre_asymptotic=tail.pre_asymptotic)
    try:
        row["cost_exponent"] = fit_power_law(ns, group["seconds"].to_numpy()).slope
    except StratbenchValueError:
        pass
    if heavy_tail(group):
        row.update(verdict=HEAVY_TAIL_VERDICT, asymptotic_verdict=HEAVY_TAIL_VERDICT)
    return row


def fit_table(cells: pd.DataFrame) -> pd.DataFrame:
    """One :func:`fit_group` row per integrand x dim x layout x warp, in the cells' order."""
    rows = [fit_group(g) for _, g in cells.groupby(GROUP, sort=False)]
    return pd.DataFrame(rows, columns=FIT_COLUMNS)


def speed_table(cells: pd.DataFrame) -> pd.DataFrame:
    """Speed against error at each group's largest n.

    Columns: the group, n, rmse, seconds_per_trial, efficiency = 1 / (mse * seconds per trial)
    and ``vs_independent``, the efficiency over that of the ``independent`` layout on the same
    integrand, dim and warp (NaN when the experiment has none).
    """
    largest = cells.loc[cells.groupby(GROUP, sort=False)["n"].idxmax()]
    table = largest[GROUP + ["sampler", "warp", "n", "rmse", "seconds_per_trial", "efficiency"]]
    table = table.reset_index(drop=True)
    plain = table[table["sampler"] == "independent"]
    base = plain.set_index(["integrand_label", "dim", "warp_label"])["efficiency"]
    base = base[~base.index.duplicated()]
    keys = pd.MultiIndex.from_frame(table[["integrand_label", "dim", "warp_label"]])
    table["vs_independent"] = table["efficiency"].to_numpy() / base.reindex(keys).to_numpy()
    return table


def halving_table(fits: pd.DataFrame) -> pd.DataFrame:
    """Fitted samples-to-halve-the-variance by dim (columns) for each integrand x layout x
    warp (rows), under the seed text's row; each cell reads ``fitted (expected)``.
    """
    dims = sorted(int(d) for d in fits["dim"].unique())
    rows = [{"group": "seed text (smooth, jittered)",
             **{f"d={d}": _num(SEED_HALVING.get(d)) for d in dims}}]
    for (integrand, layout, warp), g in fits.groupby(
            ["integrand_label", "layout_label", "warp_label"], sort=False):
        row = {"group": f"{integrand} / {layout}" + ("" if warp == DEFAULT_WARP else f" / {warp}")}
        for _, fit in g.iterrows():
            row[f"d={int(fit['dim'])}"] = (
                f"{_num(fit['fitted_halving_factor'])} ({_num(fit['halving_factor'])})"
                if _fitted(fit) else str(fit["verdict"]))
        rows.append(row)
    return pd.DataFrame(rows).fillna("")


def black_fraction(points: torch.Tensor, m: int) -> torch.Tensor:
    """Fraction of the m x m pixels that no point of each set falls in.

    Parameters
    ----------
    points : torch.Tensor
        ``(trials, n, 2)`` points in the unit square.
    """
    cells = (points * m).long().clamp_(0, m - 1)
    index = cells[..., 0] * m + cells[..., 1]
    hit = torch.zeros(points.shape[0], m * m, dtype=torch.bool)
    hit.scatter_(1, index, True)
    return 1.0 - hit.double().mean(dim=1)


def pixel_coverage(seed: int, m: int = PIXELS_M, trials: int = PIXELS_TRIALS) -> dict:
    """The seed text's picture: n = m^2 dots thrown into m x m pixels, independent vs
    jittered; the fraction of pixels left black, from actual samples.

    Returns
    -------
    dict
        ``m``, ``trials``, per layout ``points`` (the first set, ``(m^2, 2)``), ``first``
        (its black fraction), ``mean`` (over ``trials`` sets), and ``expected_independent``
        = (1 - 1/m^2)^(m^2), about e^-1.
    """
    out = {"m": m, "trials": trials, "expected_independent": (1 - 1 / m**2) ** (m**2)}
    for name in ("independent", "jittered"):
        gen = torch.Generator().manual_seed(derive_seed(seed, "pixels", name))
        points = _samplers.get(name).sample(m * m, 2, trials=trials, generator=gen)
        fractions = black_fraction(points, m)
        out[name] = {"points": points[0], "first": float(fractions[0]),
                     "mean": float(fractions.mean())}
    return out


def _num(value, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{value:.{digits}f}"


def _fitted(fit) -> bool:
    return isinstance(fit["slope"], float) and math.isfinite(fit["slope"]) and \
        fit["verdict"] != HEAVY_TAIL_VERDICT


def _warp_shown(row) -> str:
    """The warp's label, or for the domain default the warp it resolved to."""
    return row["warp"] if row["warp_label"] == DEFAULT_WARP else row["warp_label"]


def _markdown(table: pd.DataFrame) -> str:
    header = "| " + " | ".join(map(str, table.columns)) + " |"
    rule = "|" + "|".join("---" for _ in table.columns) + "|"
    body = ["| " + " | ".join(str(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join([header, rule, *body])


def _slope_rows(fits: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for _, fit in fits.iterrows():
        warp = _warp_shown(fit)
        if _fitted(fit):
            slope = (f"{fit['slope']:.3f} ± {fit['stderr']:.3f} "
                     f"[{fit['ci_low']:.3f}, {fit['ci_high']:.3f}]")
            tail = (f"{fit['asymptotic_slope']:.3f} [{fit['asymptotic_ci_low']:.3f}, "
                    f"{fit['asymptotic_ci_high']:.3f}], N {int(fit['asymptotic_n_min'])}–"
                    f"{int(fit['asymptotic_n_max'])}")
        else:
            slope = tail = "—"
        rows.append({
            "integrand": fit["integrand_label"], "dim": int(fit["dim"]),
            "layout": fit["layout_label"], "warp": warp,
            "N": f"{int(fit['n_min'])}–{int(fit['n_max'])} ({int(fit['points'])})",
            "slope ± se [95% CI]": slope, "expected": _num(fit["expected"], 3),
            "verdict": fit["verdict"], "asymptotic fit": tail,
            "asymptotic verdict": fit["asymptotic_verdict"] if _fitted(fit) else "—",
        })
    return pd.DataFrame(rows)


def _sig(value) -> str:
    return f"{value:.3g}" if isinstance(value, (int, float)) and math.isfinite(value) else "—"


def _speed_rows(speed: pd.DataFrame) -> pd.DataFrame:
    exact = speed["rmse"] == 0
    return pd.DataFrame({
        "integrand": speed["integrand_label"], "dim": speed["dim"],
        "layout": speed["layout_label"], "warp": speed.apply(_warp_shown, axis=1),
        "N": speed["n"],
        "RMSE": speed["rmse"].map(_sig),
        "s / trial": speed["seconds_per_trial"].map(_sig),
        "efficiency 1/(MSE·s)": speed["efficiency"].map(_sig).where(~exact, "∞ (exact)"),
        "× independent": speed["vs_independent"].map(_sig).where(~exact, "∞"),
    })


def _header(manifest: dict) -> list[str]:
    config = manifest.get("config", {})
    git = manifest.get("git") or {}
    commit = git.get("commit")
    commit = "not a git checkout" if commit is None else \
        f"{commit[:12]}{' (dirty)' if git.get('dirty') else ''}"
    versions = manifest.get("versions", {})
    box = manifest.get("machine", {})
    lines = [f"# {config.get('name', 'experiment')}", ""]
    if config.get("description"):
        lines += [config["description"].strip(), ""]
    resumed = len(manifest.get("resumed", []))
    lines += [
        f"- status: {manifest.get('status')}, {manifest.get('cells_done')} of "
        f"{manifest.get('cells_total')} cells; started {manifest.get('started')}, finished "
        f"{manifest.get('finished')} ({manifest.get('run_seconds', '?')} s of running"
        + (f"; resumed {resumed}×)" if resumed else ")"),
        f"- {config.get('trials')} trials per cell, seed {config.get('seed')}, "
        f"{config.get('dtype')} on {config.get('device')}, {manifest.get('torch_threads')} "
        f"torch threads",
        f"- stratbench {versions.get('stratbench')}, torch {versions.get('torch')}, numpy "
        f"{versions.get('numpy')}, python {versions.get('python')}; commit {commit}",
        f"- machine: {box.get('platform')}, {box.get('cpu_count')} CPUs", "",
    ]
    return lines


def render_markdown(manifest: dict, cells: pd.DataFrame, fits: pd.DataFrame,
                    pixels: dict, plots: list[str], plot_note: str | None = None) -> str:
    """The text of report.md."""
    lines = _header(manifest)
    lines += [
        "## Convergence: fitted against expected slopes", "",
        "Var ∝ N^slope, fitted by weighted least squares of log variance on log N (weights "
        "from each variance's standard error) over every N, and again over the asymptotic "
        "window (the smallest N dropped while a curvature test rejects a straight line). "
        "Verdicts compare the 95% interval with the expected slope (THEORY.md): consistent, "
        "faster (steeper than theory) or slower. A warped integrand is expected to keep the "
        f"integrand's own smoothness class. Groups with fewer than {MIN_POINTS} distinct N are "
        "not fitted; a group whose h = f(T(u))/p(T(u)) may be unbounded and has a tail index "
        "below 2 (Hill's estimator, 99.99% interval: the variance is infinite) is reported as "
        "such instead of with a slope.", "",
        _markdown(_slope_rows(fits)), "",
    ]
    heavy = fits[(fits["tail_index"] < 2) & (fits["tail_variance"] == "finite")]
    if len(heavy):
        lines += ["Heavy-tailed samples of a bounded h (finite variance, but the sampled tail "
                  "index is below 2, so variance estimates settle slowly and the slopes are "
                  "pre-asymptotic):", ""]
        lines += [f"- {f['integrand_label']}, dim {int(f['dim'])}, {f['warp_label']}: tail "
                  f"index {f['tail_index']:.2f}"
                  for _, f in heavy.drop_duplicates(["integrand_label", "dim", "warp_label"]).iterrows()]
        lines.append("")
    pre = fits[fits["pre_asymptotic"].fillna(False).astype(bool)]
    if len(pre):
        lines += ["Pre-asymptotic ranges (N left out of the asymptotic fit):", ""]
        lines += [f"- {f['integrand_label']}, dim {int(f['dim'])}, {f['layout_label']}: "
                  f"N < {int(f['asymptotic_n_min'])}" for _, f in pre.iterrows()]
        lines.append("")
    lines += [
        "## Samples needed to halve the variance", "",
        "2^(1/|slope|), fitted (expected in parentheses). The seed text gives 1.26, 1.41, "
        "1.52, 1.59, 1.64, 1.68 for smooth integrands under jittered sampling in d = 1…6, "
        f"and {SEED_HALVING_PLAIN_MC:.2f} for plain Monte Carlo.", "",
        _markdown(halving_table(fits)), "",
        "## Speed against error", "",
        "At each group's largest N: efficiency = 1 / (MSE × seconds per trial), higher is "
        "better; × independent is the ratio to the independent layout on the same integrand, "
        "dim and warp.", "",
        _markdown(_speed_rows(speed_table(cells))), "",
    ]
    m, ind, jit = pixels["m"], pixels["independent"], pixels["jittered"]
    lines += [
        "## Dots into pixels (the seed text's picture)", "",
        f"n = {m * m} dots thrown into {m}×{m} pixels. Pixels left black: independent "
        f"{ind['first']:.1%} in the pictured set, {ind['mean']:.1%} on average over "
        f"{pixels['trials']} sets (expected (1 − 1/n)^n = {pixels['expected_independent']:.1%}"
        f" ≈ e^−1); jittered {jit['first']:.1%} pictured, {jit['mean']:.1%} on average.", "",
    ]
    if plot_note:
        lines += [f"Plots: {plot_note}", ""]
    for plot in plots:
        lines += [f"![{Path(plot).stem}]({plot})", ""]
    return "\n".join(lines)


def write_report(root: str | Path, fits: pd.DataFrame | None = None) -> Path:
    """(Re)compute fits.csv, report.md and the plots of the result directory ``root``.

    Parameters
    ----------
    root : str or pathlib.Path
        A result directory holding ``cells.csv`` and ``manifest.json``.
    fits : pandas.DataFrame, optional
        Fits already computed from the same cells (recomputed when omitted).

    Returns
    -------
    pathlib.Path
        The path of report.md.
    """
    from . import plots as _plots

    store = ResultDir(root)
    cells = store.read_cells_table()
    manifest = store.read_manifest() or {}
    if fits is None:
        fits = fit_table(cells)
        write_table(store.path(FITS_CSV), fits)
    pixels = pixel_coverage(int(manifest.get("seed", 0) or 0))
    made, note = _plots.write_plots(store.path(PLOTS_DIR), cells, fits, pixels)
    relative = [f"{PLOTS_DIR}/{Path(p).name}" for p in made]
    text = render_markdown(manifest, cells, fits, pixels, relative, note)
    atomic_write_text(store.path(REPORT), text)
    return store.path(REPORT)
