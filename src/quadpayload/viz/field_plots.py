"""Figures of a Monte Carlo field study's runs table (one row per run: ``controller``, ``axis``,
``condition``, ``level``, ``draw``, ``run_id``, ``status``, ``success`` and the measures of
:data:`quadpayload.sim.names.MEASURES`): the success rate of every controller in every
condition as a heat map, the distribution of a measure per controller as box plots, and per
numeric condition axis the success rate and a measure's median with its interquartile band
against the axis' level.

A run that did not complete carries NaN measures; the distributions and the medians use the
completed runs with a finite value, the success rates every run of a cell. Colour is the
controller (``presentation.CONTROLLER_LOOKS`` for a label that names a controller kind, the
Okabe-Ito palette for the study's other labels), each controller also has its own marker and
line style so a grey print tells them apart. Matplotlib without pyplot, as in ``style``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from quadpayload.sim.names import AXES, MEASURES, untuned
from quadpayload.viz.presentation import controller_look
from quadpayload.viz.style import (
    EXTRA_COLORS,
    FORMATS,
    QUAD_STYLES,
    header,
    log_axis,
    new_figure,
    panel_figure,
    save_figure,
    styled,
)

COMPLETED = "completed"
# the condition axes in the order the study lists them (an unlisted axis follows, as it comes)
AXIS_ORDER = tuple(AXES)
MAIN_MEASURES = ("payload_rms_m", "formation_rms_m", "saturation_share", "thrust_impulse_ns")
DEGRADATION_MEASURE = "payload_rms_m"
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
# colours for study labels without a look: the spare controller colours, never a quad's
FALLBACK_COLORS = (*EXTRA_COLORS, "#999999")
HEATMAP_CMAP = "viridis"      # sequential, colour-blind safe, readable in grey
MISSING_CELL = "#dddddd"      # a controller without runs in a condition
DECADES_FOR_LOG = 2.0         # a positive measure spanning this many decades is drawn on log y


def measure_label(measure: str) -> str:
    """A measure's name and unit (the column name where none is listed)."""
    return MEASURES[measure].label if measure in MEASURES else measure


def measure_axis(measure: str) -> str:
    """A measure's short y label with its unit."""
    return MEASURES[measure].axis if measure in MEASURES else measure


def axis_name(axis: str) -> str:
    """A condition axis in words."""
    return AXES[axis].words if axis in AXES else axis.replace("_", " ")


# --- the table's order and the controllers' looks --------------------------------------------

def controllers(runs: pd.DataFrame) -> list[str]:
    """The controllers in the order they first appear."""
    return list(dict.fromkeys(runs["controller"]))


def axes_in_order(runs: pd.DataFrame) -> list[str]:
    """The condition axes present, in :data:`AXIS_ORDER` (unlisted ones after, as they come)."""
    present = list(dict.fromkeys(runs["axis"]))
    return [a for a in AXIS_ORDER if a in present] + [a for a in present if a not in AXIS_ORDER]


def conditions(runs: pd.DataFrame, axis: str) -> list[str]:
    """An axis' conditions by level (NaN levels last), ties in the order they first appear."""
    rows = runs[runs["axis"] == axis]
    level = pd.to_numeric(rows["level"], errors="coerce")
    first = level.groupby(rows["condition"], sort=False).min()
    order = {c: i for i, c in enumerate(first.index)}
    return sorted(first.index, key=lambda c: (bool(np.isnan(first[c])),
                                              float(np.nan_to_num(first[c])), order[c]))


def numeric_axes(runs: pd.DataFrame) -> list[str]:
    """The axes whose every run has a finite level and that have at least two levels."""
    out = []
    for axis in axes_in_order(runs):
        level = pd.to_numeric(runs.loc[runs["axis"] == axis, "level"], errors="coerce")
        if np.isfinite(level).all() and level.nunique() >= 2:
            out.append(axis)
    return out


def controller_styles(labels: Sequence[str]) -> dict[str, dict]:
    """Colour, marker and line style per controller label: the look's colour where the label
    names a controller kind ("smc-unknown" is smc_unknown), else a palette colour no other
    label of the figure has; a tuned contestant ("nsmc (tuned)") shares its hand-set twin's
    colour and has a marker and line style of its own."""
    colors: dict[str, str] = {}
    own = [label for label in labels if untuned(label) not in labels or untuned(label) == label]
    for label in own:
        c = controller_look(untuned(label).replace("-", "_")).color
        if c is not None and c not in colors.values():
            colors[label] = c
    spare = [c for c in FALLBACK_COLORS if c not in colors.values()]
    for label in own:
        if label not in colors:
            colors[label] = spare.pop(0) if spare else "#999999"
    for label in labels:
        colors.setdefault(label, colors.get(untuned(label), "#999999"))
    return {label: {"color": colors[label], "marker": MARKERS[i % len(MARKERS)],
                    "ls": QUAD_STYLES[i % len(QUAD_STYLES)]} for i, label in enumerate(labels)}


def _legend(styles: dict[str, dict], names: dict[str, str] | None = None):
    handles = [Line2D([], [], lw=1.4, ms=4, **s) for s in styles.values()]
    return handles, [(names or {}).get(k, k) for k in styles]


def _completed(runs: pd.DataFrame, measure: str) -> pd.DataFrame:
    """The completed runs with a finite value of ``measure``."""
    ok = runs[(runs["status"] == COMPLETED)]
    return ok[np.isfinite(pd.to_numeric(ok[measure], errors="coerce"))]


def _draws(per_cell: pd.Series) -> str:
    """The number of draws per cell, "4" or "3–4"."""
    lo, hi = int(per_cell.min()), int(per_cell.max())
    return f"{lo}" if lo == hi else f"{lo}–{hi}"


def spans_decades(values) -> bool:
    """True for positive values spanning at least :data:`DECADES_FOR_LOG` decades."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return bool(v.size and (v > 0).all() and np.log10(v.max() / v.min()) >= DECADES_FOR_LOG)


# --- the success heat map ---------------------------------------------------------------------

def success_counts(runs: pd.DataFrame) -> pd.DataFrame:
    """Per controller, axis and condition: ``k`` successful runs of ``n``, and the ``rate`` (a
    missing ``success`` counts as a failure)."""
    g = runs.assign(success=runs["success"].eq(True)).groupby(
        ["controller", "axis", "condition"], sort=False)["success"]
    out = pd.DataFrame({"k": g.sum().astype(int), "n": g.size().astype(int)})
    out["rate"] = out["k"] / out["n"]
    return out


@styled
def success_heatmap(runs: pd.DataFrame) -> Figure:
    """Success rate of every controller (rows) in every condition (columns, grouped by axis in
    :data:`AXIS_ORDER`), each cell annotated with the rate and "k/n"; grey where a controller
    has no run in a condition. Each cell's text has the gid ``controller|axis|condition``."""
    names = controllers(runs)
    columns = [(a, c) for a in axes_in_order(runs) for c in conditions(runs, a)]
    counts = success_counts(runs)
    rate = np.full((len(names), len(columns)), np.nan)
    for i, ctrl in enumerate(names):
        for j, (a, c) in enumerate(columns):
            if (ctrl, a, c) in counts.index:
                rate[i, j] = counts.loc[(ctrl, a, c), "rate"]
    cell_w, cell_h = 0.62, 0.42
    left = 0.25 + max(len(n) for n in names) * 8.0 * 0.6 / 72.0
    width = max(5.0, left + cell_w * len(columns) + 1.0)
    longest = max(len(str(c)) for _, c in columns)
    bottom = 0.25 + longest * 8.0 * 0.6 / 72.0 * 0.75       # labels at 50 degrees
    height = cell_h * len(names) + bottom + 1.45
    fig = new_figure((width, height))
    map_w, bar_w, gap = cell_w * len(columns), 0.15, 0.15
    ax, cax = fig.subplots(1, 2, width_ratios=[map_w, bar_w])
    fig.subplots_adjust(left=left / width, right=1.0 - 0.55 / width, bottom=bottom / height,
                        wspace=gap / ((map_w + bar_w) / 2.0))   # a fraction of the mean width
    cmap = matplotlib.colormaps[HEATMAP_CMAP].with_extremes(bad=MISSING_CELL)
    norm = Normalize(0.0, 1.0)
    image = ax.imshow(np.ma.masked_invalid(rate), cmap=cmap, norm=norm, aspect="auto",
                      interpolation="nearest")
    ax.grid(False)
    for i, ctrl in enumerate(names):
        for j, (a, c) in enumerate(columns):
            if np.isnan(rate[i, j]):
                text, color = "no runs", "#444444"
            else:
                k, n = counts.loc[(ctrl, a, c), ["k", "n"]]
                text = f"{rate[i, j]:.0%}\n{k}/{n}"
                r, g, b, _ = cmap(norm(rate[i, j]))
                color = "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"
            ax.text(j, i, text, ha="center", va="center", fontsize=6.5, color=color,
                    gid=f"{ctrl}|{a}|{c}", linespacing=1.1)
    ax.set_yticks(range(len(names)), names)
    ax.set_xticks(range(len(columns)), [str(c) for _, c in columns], rotation=50, ha="right",
                  rotation_mode="anchor")
    ax.tick_params(length=0)
    # the axes' groups: a white gap between them and their names on top
    start = 0
    for a in axes_in_order(runs):
        n = len(conditions(runs, a))
        if start:
            ax.axvline(start - 0.5, color="white", lw=3)
        words = axis_name(a) if n > 1 else axis_name(a).replace(" ", "\n")
        ax.text(start + (n - 1) / 2.0, 1.02, words, transform=ax.get_xaxis_transform(),
                ha="center", va="bottom", fontsize=7.5, fontweight="bold", linespacing=1.0)
        start += n
    for side in ("left", "bottom"):
        ax.spines[side].set_visible(False)
    bar = fig.colorbar(image, cax=cax)
    bar.set_label("success rate [-]")
    bar.outline.set_visible(False)
    draws = _draws(runs.groupby(["controller", "axis", "condition"])["draw"].nunique())
    header(fig, "field study: success rate per controller and condition",
           f"{len(runs)} runs, {draws} paired draws per cell; cell: "
           "share of runs that succeed, successful / all runs", panel_titles=False)
    fig.subplots_adjust(top=fig.subplotpars.top - 0.32 / height)
    return fig


# --- the distributions of a measure -----------------------------------------------------------

def _boxes(ax, runs: pd.DataFrame, measure: str, styles: dict[str, dict]) -> None:
    """One box per controller (the completed runs with a value), in the controller's colour;
    a controller without such a run keeps its slot, marked "none"."""
    ok = _completed(runs, measure)
    for x, (ctrl, s) in enumerate(styles.items()):
        d = ok.loc[ok["controller"] == ctrl, measure].to_numpy(dtype=float)
        if not d.size:
            ax.text(x, 0.02, "none", transform=ax.get_xaxis_transform(), ha="center",
                    va="bottom", fontsize=6.5, color=s["color"], rotation=90)
            continue
        c = s["color"]
        ax.boxplot([d], positions=[x], widths=0.6, patch_artist=True, manage_ticks=False,
                   boxprops={"facecolor": c, "alpha": 0.35, "edgecolor": c},
                   medianprops={"color": c, "lw": 2.0}, whiskerprops={"color": c},
                   capprops={"color": c},
                   flierprops={"marker": s["marker"], "markersize": 2, "markeredgecolor": c})
    ax.set_xticks([])          # the legend names the controllers, in this order
    ax.set_xlim(-0.6, len(styles) - 0.4)


@styled
def measure_distributions(runs: pd.DataFrame, measure: str, *, by_axis: bool = False,
                          log: bool | None = None) -> Figure:
    """Box plots of ``measure`` per controller over every completed run, and with ``by_axis``
    one more panel per condition axis. ``log``: log y (None: where the values are positive
    and span :data:`DECADES_FOR_LOG` decades)."""
    names = controllers(runs)
    styles = controller_styles(names)
    axes_list = axes_in_order(runs) if by_axis else []
    panels = [("all conditions", runs)] + [(axis_name(a), runs[runs["axis"] == a])
                                           for a in axes_list]
    cols = min(3, len(panels))
    rows = -(-len(panels) // cols)
    fig, grid = panel_figure(rows, cols, row_height=2.1, sharex=False)
    ok = _completed(runs, measure)
    use_log = spans_decades(ok[measure]) if log is None else log
    for ax, (title, part) in zip(grid.ravel(), panels, strict=False):
        _boxes(ax, part, measure, styles)
        ax.set_title(title, loc="left", fontsize=8.5)
        if use_log and not _completed(part, measure).empty:
            log_axis(ax)
    for ax in grid.ravel()[len(panels):]:
        ax.set_visible(False)
    for ax in grid[:, 0]:
        ax.set_ylabel(measure_axis(measure))
    counts = {c: f"{c} ({(ok['controller'] == c).sum()}/{(runs['controller'] == c).sum()})"
              for c in names}
    handles, labels = _legend(styles, counts)
    header(fig, f"field study: {measure_label(measure)}",
           "box plots of the completed runs (box: quartiles, whiskers: 1.5 IQR); legend: "
           "controller (completed runs with a value / all runs)" +
           ("; log scale" if use_log else ""), handles=handles, labels=labels)
    return fig


# --- degradation along a numeric axis ---------------------------------------------------------

def _tick_labels(rows: pd.DataFrame) -> tuple[np.ndarray, list[str]]:
    """The axis' levels and a tick label each: its condition (or the level, where a level has
    several condition names)."""
    by_level = rows.groupby("level")["condition"].unique().sort_index()
    labels = [str(v[0]) if len(v) == 1 else f"{lvl:g}" for lvl, v in by_level.items()]
    return by_level.index.to_numpy(dtype=float), labels


@styled
def degradation_curves(runs: pd.DataFrame, axis: str, measure: str = DEGRADATION_MEASURE, *,
                       log: bool | None = None) -> Figure:
    """Against the level of a numeric ``axis``: the success rate per controller (top; points
    set slightly apart sideways so equal rates stay visible) and the median of ``measure``
    over the completed runs with its interquartile band (bottom). A level where a controller
    has no completed run leaves a gap in its line."""
    rows = runs[runs["axis"] == axis]
    if rows.empty:
        raise ValueError(f"no runs on the axis {axis!r}")
    level = pd.to_numeric(rows["level"], errors="coerce")
    if not np.isfinite(level).all():
        raise ValueError(f"the axis {axis!r} has runs without a numeric level")
    rows = rows.assign(level=level)
    names = controllers(runs)
    styles = controller_styles(names)
    xs, ticks = _tick_labels(rows)
    span = float(xs.max() - xs.min()) or 1.0
    fig, grid = panel_figure(2, 1, row_height=2.3)
    top, bottom = grid[:, 0]
    ok = _completed(rows, measure)
    use_log = spans_decades(ok[measure]) if log is None else log
    for i, (ctrl, s) in enumerate(styles.items()):
        mine = rows[rows["controller"] == ctrl]
        if mine.empty:
            continue
        rate = mine["success"].eq(True).groupby(mine["level"]).mean().reindex(xs)
        shift = (i - (len(styles) - 1) / 2.0) * 0.012 * span
        top.plot(xs + shift, rate.to_numpy(), lw=1.3, ms=4, **s)
        done = ok[ok["controller"] == ctrl]
        if done.empty:
            continue
        q = done[measure].astype(float).groupby(done["level"]).quantile(
            [0.25, 0.5, 0.75]).unstack().reindex(xs)
        bottom.fill_between(xs, q[0.25], q[0.75], color=s["color"], alpha=0.18, lw=0)
        bottom.plot(xs, q[0.5].to_numpy(), lw=1.3, ms=4, **s)
    top.set_ylim(-0.03, 1.05)
    top.set_ylabel("success rate [-]")
    top.set_title("share of runs that succeed", loc="left", fontsize=8.5)
    bottom.set_ylabel(measure_axis(measure))
    bottom.set_title(f"{measure_label(measure)}: median (line) and interquartile range (band) "
                     "of the completed runs", loc="left", fontsize=8.5)
    if use_log:
        log_axis(bottom)
    bottom.set_xticks(xs, ticks, rotation=20 if len(xs) > 5 else 0)
    level = AXES[axis].level if axis in AXES else None
    bottom.set_xlabel(level or f"{axis_name(axis)} level [-]")
    draws = _draws(rows.groupby(["controller", "condition"])["draw"].nunique())
    handles, labels = _legend(styles)
    header(fig, f"field study: degradation with {axis_name(axis)}",
           f"{len(rows)} runs, {draws} paired draws per controller and "
           "level; colour and marker = controller", handles=handles, labels=labels)
    return fig


# --- everything at once -----------------------------------------------------------------------

def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def write_field_figures(runs: pd.DataFrame, out_dir: str | Path,
                        formats: Sequence[str] = FORMATS) -> list[Path]:
    """Write the study's figures into ``out_dir``, each in every one of ``formats``:

    - ``field-success``: :func:`success_heatmap`;
    - ``field-dist-<measure>``: :func:`measure_distributions` by axis, for each of
      :data:`MAIN_MEASURES` the table has;
    - ``field-degradation-<axis>``: :func:`degradation_curves` of :data:`DEGRADATION_MEASURE`
      for every axis of :func:`numeric_axes` (an axis with one level has no curve).

    An empty table writes nothing."""
    out_dir = Path(out_dir)
    written: list[Path] = []
    if runs.empty:
        return written
    figs = [("field-success", lambda: success_heatmap(runs))]
    figs += [(f"field-dist-{_safe(m)}", lambda m=m: measure_distributions(runs, m, by_axis=True))
             for m in MAIN_MEASURES if m in runs.columns]
    if DEGRADATION_MEASURE in runs.columns:
        figs += [(f"field-degradation-{_safe(a)}", lambda a=a: degradation_curves(runs, a))
                 for a in numeric_axes(runs)]
    for name, draw in figs:
        fig = draw()
        written += save_figure(fig, out_dir / name, formats)
        fig.clear()
    return written
