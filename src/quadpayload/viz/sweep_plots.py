"""Figures of a sweep table: per varied parameter, each headline metric against the parameter
per controller — the median as a line with the interquartile range as a band for a numeric
parameter, box plots per value for a categorical one — and the failure rate where a run
failed; plus one overview of every controller over all runs.

Colour is the controller (``presentation.CONTROLLER_LOOKS``), line style the plant where a
sweep has several; every measure is named with its unit (:data:`METRIC_LABELS`) and every
parameter with its scenario key and unit. Matplotlib without pyplot, as in ``style``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from quadpayload.viz.presentation import PLANT_NAMES, controller_look, controller_name
from quadpayload.viz.style import (
    EXTRA_COLORS,
    FORMATS,
    QUAD_STYLES,
    header,
    new_figure,
    save_figure,
    styled,
)

# every headline metric of a sweep's table (sweep.summary.SUMMARY_METRICS): name and unit
METRIC_LABELS = {
    "steady_e_m": "steady position error, worst axis and quad [m]",
    "rms_e_m": "RMS position error, worst axis and quad [m]",
    "peak_u1": "peak thrust u1 [N]",
    "steady_mean_u1": "mean thrust u1, last 20 s [N]",
    "tv_u1_per_s": "chattering of u1: total variation [N/s]",
    "peak_u2": "peak u2 = F4 − F2 [N]",
    "tv_u2_per_s": "chattering of u2: total variation [N/s]",
    "peak_u4": "peak yaw torque u4 [N·m]",
    "tv_u4_per_s": "chattering of u4: total variation [N·m/s]",
    "min_quad_distance_m": "smallest quad-quad distance [m]",
    "min_quad_payload_distance_m": "smallest quad-payload distance [m]",
}
# the short y label of each
METRIC_AXES = {
    "steady_e_m": "steady |e| [m]", "rms_e_m": "RMS |e| [m]", "peak_u1": "peak u1 [N]",
    "steady_mean_u1": "mean u1, last 20 s [N]", "tv_u1_per_s": "TV of u1 [N/s]",
    "peak_u2": "peak u2 [N]",
    "tv_u2_per_s": "TV of u2 [N/s]", "peak_u4": "peak u4 [N·m]", "tv_u4_per_s": "TV of u4 [N·m/s]",
    "min_quad_distance_m": "distance [m]", "min_quad_payload_distance_m": "distance [m]",
}
PLOT_METRICS = ("rms_e_m", "steady_e_m", "peak_u1", "tv_u2_per_s")
MAX_CATEGORIES = 8
N_BINS = 5
COMPLETED = "completed"


def metric_label(metric: str) -> str:
    """A metric's name and unit (the column name where none is listed)."""
    return METRIC_LABELS.get(metric, metric)


def parameter_label(key: str) -> str:
    """A varied parameter's scenario key with its unit ('controller.lambda', 'payload.mass
    [kg]'); list items ('initial.quad_positions.0.1') take the list's unit."""
    from quadpayload.config.keys import scenario_keys

    base = re.sub(r"(\.\d+)+$", "", key)
    units = {r.key: r.unit for r in scenario_keys() if r.unit}
    unit = units.get(key) or units.get(base)
    return f"{key} [{unit}]" if unit else key


def _groups(table: pd.DataFrame) -> list[tuple[str, dict, pd.DataFrame]]:
    """(legend name, line style, rows) per controller (and plant, where several)."""
    plants = list(dict.fromkeys(table["plant"]))
    several = len(plants) > 1
    out, used = [], set()
    for k, ((controller, plant), g) in enumerate(table.groupby(["controller", "plant"],
                                                               sort=False)):
        color = controller_look(controller).color
        if color is None or (color, plant) in used:
            color = EXTRA_COLORS[k % len(EXTRA_COLORS)]
        used.add((color, plant))
        # the controller's label without its equation numbers, the plant where several
        name = re.sub(r" \(.*?\)", "", controller_name(controller))
        name += f", {PLANT_NAMES.get(plant, plant).split(' ')[0]}" if several else ""
        style = {"color": color, "ls": QUAD_STYLES[plants.index(plant) % len(QUAD_STYLES)]}
        out.append((name, style, g))
    return out


def numeric(values: pd.Series) -> bool:
    """True for a parameter drawn as a line: every value a number."""
    return not pd.to_numeric(values, errors="coerce").isna().any()


def parameter_bins(values: pd.Series) -> tuple[pd.Series, list[str]]:
    """Category labels of a varied parameter: its values if few, else equal-width bins."""
    num = pd.to_numeric(values, errors="coerce")
    uniq = values.unique()
    if num.isna().any() or len(uniq) <= MAX_CATEGORIES:
        try:
            order = sorted(uniq)
        except TypeError:
            order = list(uniq)
        labels = [f"{v:.3g}" if isinstance(v, float) else str(v) for v in order]
        mapping = dict(zip(order, labels, strict=True))
        return values.map(mapping), labels
    cats = pd.cut(num, bins=N_BINS)  # equal widths: a box per bin and group
    labels = [f"{iv.left:.3g}–{iv.right:.3g}" for iv in cats.cat.categories]
    return cats.cat.rename_categories(labels).astype(str), labels


def _x_points(values: pd.Series) -> tuple[np.ndarray, pd.Series]:
    """The x positions of a numeric parameter: its values if few, else the bins' centres."""
    num = pd.to_numeric(values)
    if num.nunique() <= MAX_CATEGORIES:
        return np.sort(num.unique()), num
    cats = pd.cut(num, bins=N_BINS)
    centres = np.array([iv.mid for iv in cats.cat.categories])
    return centres, cats.map(lambda iv: iv.mid).astype(float)


def _median_lines(ax, groups, xs: np.ndarray, at: pd.Series, metric: str) -> None:
    """Median per x with the interquartile range as a band, one line per group (``xs``, ``at``:
    :func:`_x_points` of the whole table, so every group shares the bins)."""
    for _, style, g in groups:
        ok = g[g["status"] == COMPLETED]
        if ok.empty:
            continue
        stats = ok[metric].groupby(at[ok.index].to_numpy()).quantile([0.25, 0.5, 0.75]).unstack()
        stats = stats.reindex(xs)
        ax.fill_between(xs, stats[0.25], stats[0.75], color=style["color"], alpha=0.18, lw=0)
        ax.plot(xs, stats[0.5], marker="o", ms=3.5, lw=1.4, **style)


def _boxes(ax, groups, bins: pd.Series, labels: list[str], metric: str) -> None:
    """Box plots per category and group; the box, whiskers and median in the group's colour
    (a box without spread is a line of that colour)."""
    width = 0.8 / max(1, len(groups))
    x = np.arange(len(labels))
    for gi, (_, style, g) in enumerate(groups):
        ok = g[g["status"] == COMPLETED]
        data = [ok.loc[bins[ok.index] == lab, metric].dropna().to_numpy() for lab in labels]
        keep = [i for i, d in enumerate(data) if d.size]
        if not keep:
            continue
        c = style["color"]
        ax.boxplot([data[i] for i in keep], positions=x[keep] - 0.4 + width * (gi + 0.5),
                   widths=width * 0.85, patch_artist=True, manage_ticks=False,
                   boxprops={"facecolor": c, "alpha": 0.35, "edgecolor": c},
                   medianprops={"color": c, "lw": 2.2}, whiskerprops={"color": c},
                   capprops={"color": c}, flierprops={"markersize": 2, "markeredgecolor": c})
    ax.set_xticks(x, labels, rotation=20 if len(labels) > 4 else 0)


def _failure_panel(ax, groups, parameter: str | None, bins=None, labels=None) -> None:
    """Share of runs diverged or invalid per group (over the parameter's values, if any)."""
    if parameter is None:
        rates = [float((g["status"] != COMPLETED).mean()) for _, _, g in groups]
        ax.bar(range(len(groups)), rates, color=[s["color"] for _, s, _ in groups], alpha=0.8)
        ax.set_xticks([])
    else:
        width = 0.8 / max(1, len(groups))
        x = np.arange(len(labels))
        for gi, (_, style, g) in enumerate(groups):
            rate = [float((g.loc[bins[g.index] == lab, "status"] != COMPLETED).mean())
                    if (bins[g.index] == lab).any() else 0.0 for lab in labels]
            ax.bar(x - 0.4 + width * (gi + 0.5), rate, width * 0.9, color=style["color"],
                   alpha=0.8)
        ax.set_xticks(x, labels, rotation=20 if len(labels) > 4 else 0)
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel("failure rate [-]")
    ax.set_title("share of runs diverged\nor invalid" if parameter is None else
                 "share of runs diverged or invalid", loc="left", fontsize=8.5)


def _failure_line(ax, groups, xs: np.ndarray, at: pd.Series) -> None:
    """Share of runs diverged or invalid against a numeric parameter, one line per group."""
    for _, style, g in groups:
        rate = (g["status"] != COMPLETED).groupby(at[g.index].to_numpy()).mean().reindex(xs)
        ax.plot(xs, rate, marker="o", ms=3.5, lw=1.4, **style)
    ax.set_ylim(-0.02, 1.05)
    ax.set_ylabel("failure rate [-]")
    ax.set_title("share of runs diverged or invalid", loc="left", fontsize=8.5)


def _legend(groups) -> tuple[list, list[str]]:
    return ([Line2D([], [], lw=1.6, marker="o", ms=3.5, **s) for _, s, _ in groups],
            [n for n, _, _ in groups])


@styled
def parameter_figure(table: pd.DataFrame, parameter: str,
                     metrics: Mapping[str, str] | tuple[str, ...] | None = None) -> Figure:
    """Each metric against ``parameter`` per controller (lines for a number, boxes for a
    category; completed runs) and, where a run failed, the failure rate."""
    metrics = list(metrics or PLOT_METRICS)
    groups = _groups(table)
    failed = bool((table["status"] != COMPLETED).any())
    n = len(metrics) + failed
    fig = new_figure((7.2, 1.1 + 1.9 * n))
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.55 / fig.get_figheight(), hspace=0.35)
    bins, labels = parameter_bins(table[parameter])
    line = numeric(table[parameter])
    xs, at = _x_points(table[parameter]) if line else (None, None)
    for ax, metric in zip(axes, metrics, strict=False):
        if line:
            _median_lines(ax, groups, xs, at, metric)
        else:
            _boxes(ax, groups, bins, labels, metric)
        ax.set_title(metric_label(metric), loc="left", fontsize=8.5)
        ax.set_ylabel(METRIC_AXES.get(metric, metric))
    if failed and line:
        _failure_line(axes[-1], groups, xs, at)
    elif failed:
        _failure_panel(axes[-1], groups, parameter, bins, labels)
    axes[-1].set_xlabel(parameter_label(parameter))
    how = ("median (line) and interquartile range (band) of the completed runs" if line else
           "box plots of the completed runs")
    header(fig, f"sweep over {parameter}", f"{len(table)} runs; {how}; colour = controller",
           handles=_legend(groups)[0], labels=_legend(groups)[1])
    return fig


@styled
def overview_figure(table: pd.DataFrame, metrics=None) -> Figure:
    """Box plots of each metric per controller over all completed runs; the failure rates
    where a run failed."""
    metrics = list(metrics or PLOT_METRICS)
    groups = _groups(table)
    failed = bool((table["status"] != COMPLETED).any())
    n = len(metrics) + failed
    fig = new_figure((2.4 * n + 0.6, 3.6))
    axes = fig.subplots(1, n, squeeze=False)[0]
    fig.subplots_adjust(left=0.7 / fig.get_figwidth(), right=0.98, bottom=0.06, wspace=0.45)
    names = [name for name, _, _ in groups]
    for ax, metric in zip(axes, metrics, strict=False):
        for gi, (_, style, g) in enumerate(groups):
            d = g.loc[g["status"] == COMPLETED, metric].dropna().to_numpy()
            if d.size:
                c = style["color"]
                ax.boxplot([d], positions=[gi], widths=0.6, patch_artist=True,
                           manage_ticks=False,
                           boxprops={"facecolor": c, "alpha": 0.35, "edgecolor": c,
                                     "linestyle": style["ls"]},
                           medianprops={"color": c, "lw": 2.2},
                           whiskerprops={"color": c, "linestyle": style["ls"]},
                           capprops={"color": c},
                           flierprops={"markersize": 2, "markeredgecolor": c})
        ax.set_xticks([])     # the legend names the groups, in this order
        ax.set_xlim(-0.6, len(names) - 0.4)
        label = metric_label(metric)
        ax.set_title("\n".join(_two_lines(label)), fontsize=8)
    if failed:
        _failure_panel(axes[-1], groups, None)
    header(fig, "sweep: every controller over all runs",
           f"{len(table)} runs; box plots of the completed runs; colour = controller",
           handles=_legend(groups)[0], labels=_legend(groups)[1])
    fig.subplots_adjust(top=fig.subplotpars.top - 0.2 / fig.get_figheight())
    return fig


def _two_lines(text: str) -> list[str]:
    """``text`` split near its middle at a space (a narrow panel's title)."""
    if len(text) < 26:
        return [text]
    mid = len(text) // 2
    spaces = [i for i, c in enumerate(text) if c == " "]
    cut = min(spaces, key=lambda i: abs(i - mid)) if spaces else mid
    return [text[:cut], text[cut + 1:]]


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def write_sweep_figures(table: pd.DataFrame, plan, out_dir: str | Path,
                        formats=FORMATS) -> list[Path]:
    """Write ``overview`` and one ``param-<key>`` per varied parameter into out_dir, each in
    every one of ``formats``."""
    out_dir = Path(out_dir)
    written: list[Path] = []
    if table.empty:
        return written
    figs = [("overview", lambda: overview_figure(table))]
    for key in plan.spec.vary:
        if table[key].nunique() > 1:
            figs.append((f"param-{_safe(key)}", lambda k=key: parameter_figure(table, k)))
    for name, draw in figs:
        fig = draw()
        written += save_figure(fig, out_dir / name, formats)
        fig.clear()
    return written
