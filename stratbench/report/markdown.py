"""report.md: the fits, the halving table, speed against error and the pictures' numbers.

Everything here is a function of the stored tables (``cells.csv``, ``manifest.json``,
``pixels.json``), so ``stratbench report DIR`` recomputes the fits, the report and the plots
without running anything; nothing here samples. A directory without ``pixels.json`` (written
before the picture was stored) gets a report without the picture.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from ..analysis.group_fits import (BIAS_RULE, GROUP, HEAVY_ERRORS_RULE, HEAVY_TAIL_VERDICT, LOG_FACTOR_VERDICT,
                             MIN_POINTS, PLAIN_TECHNIQUE, fit_table, with_techniques)
from ..core.domains import DEFAULT_WARP
from ..core.stats import SLOPE_CONFIDENCE
from ..core.files import atomic_write_text, write_table
from ..experiment.store import (FITS_CSV, PLOTS_DIR, REPORT, ResultDir, incomplete_note,
                                read_error_images, read_pixels)
from .error_bars import coverage_section
from .formatting import frame_table
from .point_quality import quality_section
from .technique_section import technique_section

#: samples needed to halve the variance of a smooth integrand under jittered sampling,
#: d = 1..6, by Mitchell's (1996) rule as the CGAFaq entry on stratified sampling tabulates it,
#: and for plain Monte Carlo
MITCHELL_HALVING = {1: 1.26, 2: 1.41, 3: 1.52, 4: 1.59, 5: 1.64, 6: 1.68}
PLAIN_MC_HALVING = 2.00
#: where the expected slopes are documented, relative to the repository's root
THEORY_DOC = "docs/theory.md"
#: marks a verdict whose errors are heavy-tailed
HEAVY_MARK = "⚠"


def speed_table(cells: pd.DataFrame) -> pd.DataFrame:
    """Tabulate speed against error at each group's largest n.

    Parameters
    ----------
    cells : pandas.DataFrame
        The cells table (``cells.csv``).

    Returns
    -------
    pandas.DataFrame
        One row per integrand x dim x layout x warp x technique: the group's columns,
        ``sampler``, ``warp``, ``n``, ``rmse``, ``seconds_per_trial``, ``efficiency`` = 1 /
        (MSE x seconds per trial) and ``vs_independent``, the efficiency over that of the
        plain ``independent`` layout on the same integrand, dim and warp (NaN when the
        experiment has none).
    """
    cells = with_techniques(cells)
    largest = cells.loc[cells.groupby(GROUP, sort=False)["n"].idxmax()]
    table = largest[GROUP + ["sampler", "warp", "n", "rmse", "seconds_per_trial", "efficiency"]]
    table = table.reset_index(drop=True)
    plain = table[(table["sampler"] == "independent")
                  & (table["technique_label"] == PLAIN_TECHNIQUE)]
    base = plain.set_index(["integrand_label", "dim", "warp_label"])["efficiency"]
    base = base[~base.index.duplicated()]
    keys = pd.MultiIndex.from_frame(table[["integrand_label", "dim", "warp_label"]])
    table["vs_independent"] = table["efficiency"].to_numpy() / base.reindex(keys).to_numpy()
    return table


def halving_table(fits: pd.DataFrame) -> pd.DataFrame:
    """Tabulate the fitted samples-to-halve-the-variance, 2^(1/|slope|), beside theory.

    The first row is Mitchell's [1]_ table for smooth integrands under jittered sampling
    (:data:`MITCHELL_HALVING`).

    Parameters
    ----------
    fits : pandas.DataFrame
        The fits table (``fits.csv``).

    Returns
    -------
    pandas.DataFrame
        A ``group`` column (integrand / layout, and the warp unless it is the default) and
        one ``d=<dim>`` column per dim; each entry reads ``fitted (expected)`` to two
        decimals, or the verdict of a group that was not fitted, or ``""`` where the group
        does not run in that dim.

    References
    ----------
    .. [1] D. P. Mitchell, "Consequences of stratified sampling in graphics", Proceedings of
       SIGGRAPH 96, 1996.
    """
    dims = sorted(int(d) for d in fits["dim"].unique())
    rows = [{"group": "Mitchell 1996 (smooth, jittered)",
             **{f"d={d}": _num(MITCHELL_HALVING.get(d)) for d in dims}}]
    fits = with_techniques(fits)
    for (integrand, layout, warp, technique), g in fits.groupby(
            ["integrand_label", "layout_label", "warp_label", "technique_label"], sort=False):
        row = {"group": f"{integrand} / {layout}" + ("" if warp == DEFAULT_WARP else f" / {warp}")
                        + ("" if technique == PLAIN_TECHNIQUE else f" + {technique}")}
        for _, fit in g.iterrows():
            row[f"d={int(fit['dim'])}"] = (
                f"{_num(fit['fitted_halving_factor'])} ({_num(fit['halving_factor'])})"
                if _fitted(fit) else str(fit["verdict"]))
        rows.append(row)
    return pd.DataFrame(rows).fillna("")


def _num(value, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{value:.{digits}f}"


def _fitted(fit) -> bool:
    return isinstance(fit["slope"], float) and math.isfinite(fit["slope"]) and \
        fit["verdict"] != HEAVY_TAIL_VERDICT


def _layout_shown(row) -> str:
    """The layout's label, then ``" + <technique>"`` unless the technique is plain."""
    technique = row.get("technique_label", PLAIN_TECHNIQUE)
    return row["layout_label"] + ("" if technique == PLAIN_TECHNIQUE else f" + {technique}")


def _warp_shown(row) -> str:
    """The warp's label, or for the domain default the warp it resolved to."""
    return row["warp"] if row["warp_label"] == DEFAULT_WARP else row["warp_label"]


def confidence_label(fits: pd.DataFrame) -> str:
    """Label the confidence level of the fits' slope intervals.

    Parameters
    ----------
    fits : pandas.DataFrame
        The fits table; its ``confidence`` column gives the level when it holds one value.

    Returns
    -------
    str
        The level as a percentage, e.g. ``"99.99%"``; :data:`SLOPE_CONFIDENCE` when the
        table states no single level.
    """
    levels = fits["confidence"].dropna().unique() if "confidence" in fits else []
    level = float(levels[0]) if len(levels) == 1 else SLOPE_CONFIDENCE
    return f"{100 * level:.4g}%"


def _verdict_shown(fit, column: str = "verdict") -> str:
    verdict = str(fit[column])
    return f"{verdict} {HEAVY_MARK}" if bool(fit.get("heavy_errors", False)) else verdict


def _slope_rows(fits: pd.DataFrame) -> pd.DataFrame:
    rows = []
    level = confidence_label(fits)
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
        finite = fit.get("finite_n_slope", math.nan)
        shows_log = (fit.get("log_power") or 0) > 0 and _fitted(fit) and math.isfinite(finite)
        rows.append({
            "integrand": fit["integrand_label"], "dim": int(fit["dim"]),
            "layout": _layout_shown(fit), "warp": warp,
            "N": f"{int(fit['n_min'])}–{int(fit['n_max'])} ({int(fit['points'])})",
            f"slope ± se [{level} CI]": slope, "expected": _num(fit["expected"], 3),
            "finite-N": _num(finite, 3) if shows_log else "",
            "verdict": _verdict_shown(fit), "kurtosis": _sig(fit.get("kurtosis")),
            "asymptotic fit": tail,
            "asymptotic verdict": _verdict_shown(fit, "asymptotic_verdict")
            if _fitted(fit) else "—",
        })
    return pd.DataFrame(rows)


def _verdict_text(fits: pd.DataFrame) -> list[str]:
    """The paragraph that says how the verdicts are made and what their error rate is."""
    level = confidence_label(fits)
    fitted = int(sum(_fitted(f) for _, f in fits.iterrows()))
    alarm = 1 - SLOPE_CONFIDENCE
    rate = f"{alarm:.0e}".replace("e-0", "e-")
    return [
        "Var ∝ N^slope, fitted by weighted least squares of log variance on log N (weights "
        "from each variance's standard error) over every N, and again over the asymptotic "
        "window (the smallest N dropped while a curvature test rejects a straight line). "
        f"Intervals are {level} (the level of `stratbench.testing`): each verdict has a "
        f"{rate} false-alarm rate, so this report's {2 * fitted} verdicts ({fitted} "
        f"fitted groups, two windows each) expect at most {2 * fitted * alarm:.2g} spurious "
        "\"faster\" or \"slower\" in all (Bonferroni). Verdicts compare the interval with "
        f"the expected slope, each layout's own theory (tabulated in the theory table of `{THEORY_DOC}`, printed by `stratbench list --theory`): "
        "consistent, faster (steeper than theory), slower, or "
        f"**{LOG_FACTOR_VERDICT}**: the layout's variance is N^a (log N)^b with a log "
        "factor (scrambled nets on smooth f: b = d − 1, Owen 1997), and the interval excludes "
        "the asymptotic slope a but reaches the band between a and the finite-N prediction "
        "(column finite-N: the least-squares slope of log(N^a (log N)^b) on log N over the "
        "fitted N). A warped integrand is expected to keep the integrand's own smoothness "
        f"class. Groups with fewer than {MIN_POINTS} distinct N are not fitted; a group whose "
        "h = f(T(u))/p(T(u)) may be unbounded and has a tail index below 2 (Hill's "
        "estimator, 99.99% interval: the variance is infinite) is reported as such instead "
        "of with a slope.", "",
        f"{HEAVY_MARK} heavy-tailed errors: {HEAVY_ERRORS_RULE}. Column kurtosis is the "
        "largest over the group's N (linearly scrambled Sobol' sets in low dimensions are the "
        "usual case: a rare scramble leaves a large error).", "",
    ]


def _sig(value) -> str:
    return f"{value:.3g}" if isinstance(value, (int, float)) and math.isfinite(value) else "—"


def _speed_rows(speed: pd.DataFrame) -> pd.DataFrame:
    exact = speed["rmse"] == 0
    return pd.DataFrame({
        "integrand": speed["integrand_label"], "dim": speed["dim"],
        "layout": speed.apply(_layout_shown, axis=1), "warp": speed.apply(_warp_shown, axis=1),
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
    status = manifest.get("note") or (f"{manifest.get('status')}, {manifest.get('cells_done')} "
                                      f"of {manifest.get('cells_total')} cells")
    lines += [
        f"- status: {status}; started {manifest.get('started')}, finished "
        f"{manifest.get('finished')}" + (f" (resumed {resumed}×)" if resumed else ""),
        f"- run time: {manifest.get('run_seconds', '?')} s wall, "
        f"{manifest.get('worker_seconds', '?')} s summed over the shards; {_executor(manifest)}",
        f"- {config.get('trials')} trials per cell, seed {config.get('seed')}, "
        f"{config.get('dtype')} on {config.get('device')}, {manifest.get('torch_threads')} "
        f"torch threads",
        f"- stratbench {versions.get('stratbench')}, torch {versions.get('torch')}, numpy "
        f"{versions.get('numpy')}, python {versions.get('python')}; commit {commit}",
        f"- machine: {box.get('platform')}, {box.get('cpu_count')} CPUs", "",
    ]
    return lines


def _executor(manifest: dict) -> str:
    """What ran the shards, in words."""
    executor = manifest.get("executor") or {"kind": "in-process"}
    if executor.get("kind") != "dask":
        return "in one process"
    return (f"Dask at {executor.get('scheduler')}, {executor.get('workers')} workers × "
            f"{executor.get('threads_per_worker')} torch threads")


def _pixels_section(pixels: dict) -> list[str]:
    m, target = pixels["m"], pixels["n_target"]
    rows, notes = [], []
    for panel in pixels["panels"]:
        if panel.get("note"):
            notes.append(f"- {panel['layout']}: {panel['note']}")
        if not panel.get("n"):
            continue
        rows.append({
            "layout": panel["layout"], "n": panel["n"],
            "black, pictured set": f"{panel['black_first']:.1%}",
            f"black, mean of {pixels['trials']} sets": f"{panel['black_mean']:.2%} ± "
                                                      f"{panel['black_stderr']:.2%}",
            "independent points, expected": f"{panel['independent_expected']:.1%}",
        })
    lines = [
        "## Dots into pixels", "",
        f"The picture of the CGAFaq entry on stratified sampling: n = {target} dots thrown "
        f"into {m}×{m} pixels by each layout of this experiment; the fraction of pixels left "
        f"black, in the pictured set and on average over {pixels['trials']} sets (± its "
        "standard error). Independent dots leave (1 − 1/m²)^n of them black "
        f"({pixels['expected_independent']:.1%} ≈ e^−1 at n = m²).", "",
    ]
    if rows:
        lines += [frame_table(pd.DataFrame(rows)), ""]
    if notes:
        lines += notes + [""]
    return lines


def _screen_section(cells: pd.DataFrame) -> list[str]:
    """The screen-space error table of a run with ``image``."""
    shown = pd.DataFrame({
        "integrand": cells["integrand_label"], "dim": cells["dim"], "layout": cells["layout_label"],
        "n": cells["n"], "per-pixel MSE": (cells["error_rms"] ** 2).map(_sig),
        "low-frequency error": cells["low_frequency_error"].map(lambda v: f"{v:.4f}"),
        "white noise": cells["low_frequency_white"].map(lambda v: f"{v:.4f}"),
    })
    return ["## Screen-space error", "",
            "Each cell's trials are the pixels of an image. Low-frequency error: the share of "
            "the error image's energy below a quarter of the Nyquist frequency (zero frequency "
            "included); white noise: what errors independent across pixels give on average. "
            "Per-pixel MSE: the mean over the pixels of the squared error.", "",
            frame_table(shown), ""]


def render_markdown(manifest: dict, cells: pd.DataFrame, fits: pd.DataFrame,
                    pixels: dict | None, plots: list[str], plot_note: str | None = None) -> str:
    """Write the text of report.md from the stored tables.

    The sections: the run's header (status, times, versions, machine), fitted against
    expected slopes with the biased, heavy-tailed and pre-asymptotic groups, the halving
    table (against Mitchell's [1]_), speed against error, the dots-into-pixels numbers, and
    the plots. The text of the slopes' section cites the log factor of scrambled nets [2]_.

    Parameters
    ----------
    manifest : dict
        The run's manifest (entries it lacks show as ``None`` or ``?`` in the header).
    cells : pandas.DataFrame
        The cells table.
    fits : pandas.DataFrame
        The fits table computed from ``cells``.
    pixels : dict or None
        The stored dots-into-pixels picture; None leaves its section out.
    plots : list of str
        Paths of the plots relative to the result directory, each shown as an image.
    plot_note : str, optional
        Why plots are missing, shown above them (e.g. matplotlib is not installed).

    Returns
    -------
    str
        The markdown.

    References
    ----------
    .. [1] D. P. Mitchell, "Consequences of stratified sampling in graphics", Proceedings of
       SIGGRAPH 96, 1996.
    .. [2] A. B. Owen, "Scrambled net variance for integrals of smooth functions", Annals of
       Statistics 25(4), 1997.
    """
    lines = _header(manifest)
    lines += ["## Convergence: fitted against expected slopes", "", *_verdict_text(fits),
              frame_table(_slope_rows(fits)), ""]
    biased = fits[fits["biased_cells"].fillna(0) > 0] if "biased_cells" in fits else fits.iloc[:0]
    if len(biased):
        lines += [f"**Biased cells** ({BIAS_RULE}):", ""]
        lines += [f"- {f['integrand_label']}, dim {int(f['dim'])}, {f['layout_label']}, "
                  f"{_warp_shown(f)}: {f['warning']}" for _, f in biased.iterrows()]
        lines.append("")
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
        "2^(1/|slope|), fitted (expected in parentheses). Mitchell's (1996) rule gives 1.26, "
        "1.41, 1.52, 1.59, 1.64, 1.68 for smooth integrands under jittered sampling in "
        f"d = 1…6 (as the CGAFaq entry on stratified sampling tabulates it), and "
        f"{PLAIN_MC_HALVING:.2f} for plain Monte Carlo.", "",
        frame_table(halving_table(fits)), "",
        "## Speed against error", "",
        "At each group's largest N: efficiency = 1 / (MSE × seconds per trial), higher is "
        "better; × independent is the ratio to the independent layout on the same integrand, "
        "dim and warp. Seconds come from one timed batch of every trial per cell, so at small "
        "N they are noisy (`stratbench bench` times repeats).", "",
        frame_table(_speed_rows(speed_table(cells))), "",
        *technique_section(cells),
    ]
    if pixels:
        lines += _pixels_section(pixels)
    if "low_frequency_error" in cells:
        lines += _screen_section(cells)
    if plot_note:
        lines += [f"Plots: {plot_note}", ""]
    for plot in plots:
        lines += [f"![{Path(plot).stem}]({plot})", ""]
    return "\n".join(lines)


def write_report(root: str | Path, fits: pd.DataFrame | None = None) -> Path:
    """Recompute fits.csv, report.md and the plots of a result directory.

    Nothing is sampled: everything comes from the stored tables. The error-bar section
    (:func:`~stratbench.report.error_bars.coverage_section`) is appended when the cells carry
    intervals, and the point-set quality section
    (:func:`~stratbench.report.point_quality.quality_section`) when they carry discrepancies.

    Parameters
    ----------
    root : str or pathlib.Path
        A result directory holding ``cells.csv`` and ``manifest.json`` (and, from runs that
        store it, ``pixels.json``); for an interrupted run, the finished cells' files (the
        report then says how many of how many cells).
    fits : pandas.DataFrame, optional
        Fits already computed from the same cells (recomputed from the cells and written to
        ``fits.csv`` when omitted).

    Returns
    -------
    pathlib.Path
        The path of report.md.

    Raises
    ------
    FileNotFoundError
        If ``root`` holds neither ``cells.csv`` nor a finished cell.
    """
    from . import plots as _plots

    store = ResultDir(root)
    cells = store.read_cells_table()
    manifest = store.read_manifest() or {}
    if not store.is_complete():  # an interrupted run: a partial report of its finished cells
        manifest = {**manifest, "note": incomplete_note(len(cells), manifest.get("cells_total"))}
    if fits is None:
        fits = fit_table(cells)
        write_table(store.path(FITS_CSV), fits)
    pixels = read_pixels(store.root)
    made, note = _plots.write_plots(store.path(PLOTS_DIR), cells, fits, pixels,
                                    read_error_images(store.root))
    relative = [f"{PLOTS_DIR}/{Path(p).name}" for p in made]
    text = render_markdown(manifest, cells, fits, pixels, relative, note)
    text += coverage_section(store.root, cells)
    text += quality_section(store.root, cells, fits)
    atomic_write_text(store.path(REPORT), text)
    return store.path(REPORT)
