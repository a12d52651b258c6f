"""Figures of an experiment's report, from its stored tables only (matplotlib, optional; the
style of :mod:`stratbench.report.style`).

* ``variance_<integrand>.png``: log-log variance against N, one panel per dim, one line per
  layout (and warp), with the expected slope drawn as a dashed reference line through each
  line's first point;
* ``speed_<integrand>.png``: RMSE against seconds per trial (speed against error);
* ``pixels.png``: the dots-into-pixels picture of the CGAFaq entry on stratified sampling, one
  panel per layout of the config (``pixels.json``; omitted when the directory has none);
* ``error_images_<integrand>_n<N>.png``: for a run with ``image``, each layout's error image
  (estimate - exact per pixel) above its radially averaged error spectrum (white noise at 1).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis.group_fits import PLAIN_TECHNIQUE, with_techniques
from ..core.domains import DEFAULT_WARP
from . import style

#: pixels picture: panels per row
PIXEL_COLUMNS = 4
PIXEL_PANEL = 2.6
PIXELS_PNG = "pixels.png"
#: why a directory gets no plots
NO_MATPLOTLIB = "skipped: matplotlib is not installed (pip install 'stratbench[plot]')"


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", str(text)).strip("_") or "plot"


def line_label(row) -> str:
    """Label a plotted line for the legend.

    Parameters
    ----------
    row : mapping or pandas.Series
        A row of the cells table (its ``layout_label``, ``warp_label`` and, where stored,
        ``technique_label``).

    Returns
    -------
    str
        The layout's label, then ``" / <warp label>"`` unless the warp is the default, then
        ``" + <technique label>"`` unless the technique is plain.
    """
    warp = row["warp_label"]
    technique = row.get("technique_label", PLAIN_TECHNIQUE)
    return row["layout_label"] + ("" if warp == DEFAULT_WARP else f" / {warp}") + \
        ("" if technique == PLAIN_TECHNIQUE else f" + {technique}")


def _lines(cells: pd.DataFrame):
    """(label, rows) per layout x warp x technique, in the cells' order."""
    cells = with_techniques(cells)
    for _, line in cells.groupby(["layout_label", "warp_label", "technique_label"], sort=False):
        yield line_label(line.iloc[0]), line.sort_values("n")


def _legend(fig, axes, heading: str | None = None) -> None:
    handles = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, handle)
    style.legend_below(fig, list(handles.values()), list(handles), heading=heading)


def variance_figure(cells: pd.DataFrame, fits: pd.DataFrame, integrand: str):
    """Plot variance against N for one integrand, a panel per dim.

    Each layout x warp is a line with error bars of one standard error, and a dashed line of
    the expected slope through its first point.

    Parameters
    ----------
    cells : pandas.DataFrame
        The cells table.
    fits : pandas.DataFrame
        The fits table (for the expected slopes).
    integrand : str
        The integrand's label.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, on an Agg canvas (see :mod:`stratbench.report.style`).
    """
    mine = with_techniques(cells[cells["integrand_label"] == integrand])
    fits = with_techniques(fits)
    dims = sorted(mine["dim"].unique())
    color = style.colors(label for label, _ in _lines(mine))
    fig, axes = style.panels(len(dims))
    for ax, dim in zip(axes, dims):
        here = mine[mine["dim"] == dim]
        for label, line in _lines(here):
            ok = line["variance"] > 0
            ax.errorbar(line["n"][ok], line["variance"][ok], yerr=line["variance_stderr"][ok],
                        fmt="o-", ms=3, lw=1, color=color[label], label=label)
            first = line.iloc[0]
            fit = fits[(fits["integrand_label"] == integrand) & (fits["dim"] == dim)
                       & (fits["layout_label"] == first["layout_label"])
                       & (fits["warp_label"] == first["warp_label"])
                       & (fits["technique_label"] == first["technique_label"])]
            expected = fit["expected"].iloc[0] if len(fit) else np.nan
            if ok.any() and expected is not None and np.isfinite(expected):
                n0, v0 = line["n"][ok].iloc[0], line["variance"][ok].iloc[0]
                n = np.array([n0, line["n"][ok].iloc[-1]], dtype=float)
                ax.plot(n, v0 * (n / n0) ** expected, "--", lw=0.8, color=color[label])
        style.log_axes(ax, xlabel="N", ylabel="variance", heading=f"{integrand}, dim {dim}")
    _legend(fig, axes, heading="dashed: expected slope through the first point")
    return fig


def speed_figure(cells: pd.DataFrame, integrand: str):
    """Plot RMSE against seconds per trial for one integrand, a panel per dim.

    Parameters
    ----------
    cells : pandas.DataFrame
        The cells table.
    integrand : str
        The integrand's label.

    Returns
    -------
    matplotlib.figure.Figure
        The figure, one line per layout x warp (cells with zero error or time left out).
    """
    mine = cells[cells["integrand_label"] == integrand]
    dims = sorted(mine["dim"].unique())
    color = style.colors(label for label, _ in _lines(mine))
    fig, axes = style.panels(len(dims))
    for ax, dim in zip(axes, dims):
        for label, line in _lines(mine[mine["dim"] == dim]):
            ok = (line["rmse"] > 0) & (line["seconds_per_trial"] > 0)
            ax.plot(line["seconds_per_trial"][ok], line["rmse"][ok], "o-", ms=3, lw=1,
                    color=color[label], label=label)
        style.log_axes(ax, xlabel="seconds per trial", ylabel="RMSE",
                       heading=f"{integrand}, dim {dim}: speed against error")
    _legend(fig, axes)
    return fig


def pixels_figure(pixels: dict):
    """Draw each layout's first point set in the m x m pixel grid, black pixels left black.

    Parameters
    ----------
    pixels : dict
        The stored picture (:func:`stratbench.experiment.pictures.pixel_coverage`); panels
        without points are left out.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per layout, titled with its black fractions.
    """
    m = pixels["m"]
    shown = [p for p in pixels["panels"] if p.get("n")]
    fig, axes = style.panels(max(1, len(shown)), columns=PIXEL_COLUMNS, panel=PIXEL_PANEL,
                             height=PIXEL_PANEL + 0.35)
    edges = np.linspace(0, 1, m + 1)
    for ax, panel in zip(axes, shown):
        points = np.asarray(panel["points"], dtype=float)
        cells = np.clip((points * m).astype(int), 0, m - 1)
        image = np.zeros((m, m))
        image[cells[:, 1], cells[:, 0]] = 1.0
        ax.imshow(image, cmap="gray", vmin=0, vmax=1.6, origin="lower", extent=(0, 1, 0, 1),
                  interpolation="nearest")
        ax.scatter(points[:, 0], points[:, 1], s=2, color="tab:orange")
        ax.vlines(edges, 0, 1, color="0.35", lw=0.3)
        ax.hlines(edges, 0, 1, color="0.35", lw=0.3)
        ax.set_xticks([])
        ax.set_yticks([])
        n_note = "" if panel["n"] == pixels["n_target"] else f", n = {panel['n']}"
        style.title(ax, f"{panel['layout']}{n_note}\n{panel['black_first']:.1%} black "
                        f"(mean {panel['black_mean']:.1%})", size=8)
    fig.suptitle(f"n = {pixels['n_target']} dots into {m}×{m} pixels (mean over "
                 f"{pixels['trials']} sets)", fontsize=style.TITLE_SIZE)
    return fig


def error_images_figure(pictures: list[dict]):
    """Draw error images side by side, each above its radially averaged spectrum.

    Parameters
    ----------
    pictures : list of dict
        Stored error images (:func:`~stratbench.experiment.store.write_error_image`), one per
        layout, with the cell's ``key``.

    Returns
    -------
    matplotlib.figure.Figure
        Two rows: each image on its own symmetric colour scale (three times its rms error),
        the spectra on one log scale.
    """
    from matplotlib.figure import Figure

    count = len(pictures)
    fig = Figure(figsize=(PIXEL_PANEL * count, 2 * PIXEL_PANEL + 0.6), layout="constrained")
    grid = fig.subplots(2, count, squeeze=False)
    floor = min(min(p["spectrum_power"]) for p in pictures)
    ceiling = max(max(p["spectrum_power"]) for p in pictures)
    for column, picture in enumerate(pictures):
        error = np.asarray(picture["error"], dtype=float)
        scale = 3 * float(np.sqrt(np.mean(error**2))) or 1.0
        top, bottom = grid[0][column], grid[1][column]
        top.imshow(error, cmap="RdBu_r", vmin=-scale, vmax=scale, origin="lower",
                   interpolation="nearest")
        top.set_xticks([])
        top.set_yticks([])
        style.title(top, f"{picture['key']['layout']}\nrms {np.sqrt(np.mean(error**2)):.3g}",
                    size=8)
        bottom.plot(picture["spectrum_radius"], picture["spectrum_power"], lw=1)
        bottom.axhline(1.0, color="0.5", lw=0.8, ls="--")
        bottom.set_yscale("log")
        bottom.set_ylim(min(floor, 0.5) / 1.5, max(ceiling, 2.0) * 1.5)
        bottom.set_xlabel("frequency (cycles per image)", fontsize=style.LABEL_SIZE)
        if column == 0:
            bottom.set_ylabel("power / mean square", fontsize=style.LABEL_SIZE)
        bottom.grid(True, alpha=0.3)
        bottom.tick_params(labelsize=style.LABEL_SIZE - 1)
    key = pictures[0]["key"]
    width, height = pictures[0]["image"]
    fig.suptitle(f"error images of {key['integrand']}, n = {key['n']} per pixel, "
                 f"{width}×{height} pixels", fontsize=style.TITLE_SIZE)
    return fig


def _error_image_groups(cells: pd.DataFrame, pictures: dict[str, dict]):
    """(file stem, pictures) per integrand x dim x n, layouts in the cells' order; pictures
    of cells not in the table (a stale file) are left out."""
    groups: dict[tuple, list[dict]] = {}
    for cell in cells["cell"]:
        picture = pictures.get(cell)
        if picture is not None:
            key = picture["key"]
            groups.setdefault((key["integrand"], key["dim"], key["n"]), []).append(picture)
    for (integrand, dim, n), shown in groups.items():
        yield f"error_images_{_slug(integrand)}_d{dim}_n{n}", shown


def write_plots(folder: str | Path, cells: pd.DataFrame, fits: pd.DataFrame,
                pixels: dict | None, error_images: dict[str, dict] | None = None
                ) -> tuple[list[Path], str | None]:
    """Write every figure of a report into a folder.

    Per integrand a variance and a speed figure; ``pixels.png`` when ``pixels`` has a panel
    with points (else a stale one is removed). Without matplotlib nothing is written.

    Parameters
    ----------
    folder : str or pathlib.Path
        The plots folder (made if missing).
    cells : pandas.DataFrame
        The cells table.
    fits : pandas.DataFrame
        The fits table.
    pixels : dict or None
        The stored dots-into-pixels picture, if any.
    error_images : dict of str to dict, optional
        The stored error images by cell id (a run with ``image``); one figure per
        integrand, dim and n.

    Returns
    -------
    paths : list of pathlib.Path
        The files written.
    note : str or None
        Why no plots were made (matplotlib missing), else None.
    """
    if not style.available():
        return [], NO_MATPLOTLIB
    folder = Path(folder)
    made = []
    for integrand in cells["integrand_label"].unique():
        slug = _slug(integrand)
        made.append(style.save_png(variance_figure(cells, fits, integrand),
                                   folder / f"variance_{slug}.png"))
        made.append(style.save_png(speed_figure(cells, integrand), folder / f"speed_{slug}.png"))
    picture = folder / PIXELS_PNG
    if pixels and any(p.get("n") for p in pixels["panels"]):
        made.append(style.save_png(pixels_figure(pixels), picture))
    else:
        picture.unlink(missing_ok=True)  # a picture left by an earlier report would be stale
    for stem, shown in _error_image_groups(cells, error_images or {}):
        made.append(style.save_png(error_images_figure(shown), folder / f"{stem}.png"))
    return made, None
