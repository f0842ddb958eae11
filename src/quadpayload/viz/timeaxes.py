"""Time axes that fit the effect: a run's time series drawn in columns of time windows, the
transient (the first 2-20 s, chosen from where the position errors settle) beside the whole
run, whose y axis is zoomed to the values after the transient so that a small steady offset is
readable, and for a run with sampled control a 0.2 s window in which the switching of the
zero-order hold is visible. The paper's reported values (``presentation.paper_marks``) are
drawn on the column they belong to: a peak on the transient, a steady value on the whole run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.transforms import blended_transform_factory

from quadpayload.viz.presentation import diverged, paper_marks, scenario_of
from quadpayload.viz.style import (
    PAPER_COLOR,
    decimate,
    panel_figure,
    quad_style,
)

TRANSIENT_CHOICES = (2.0, 5.0, 10.0, 20.0)   # s: the transient panel spans one of these
SETTLED = 0.05          # share of the error's largest deviation from its end value
SWITCHING_WINDOW = 0.2  # s: the window of a sampled run (20 periods at 100 Hz)
MIN_ZOOM = 0.02         # a zoomed y axis spans at least this share of the largest magnitude
COLUMN_POINTS = 900     # per line and column: a min/max pair per pixel column of a panel
PAPER_HANDLE = (Line2D([], [], color=PAPER_COLOR, lw=5, alpha=0.35),
                "the paper's reported value (band or line, labelled)")


@dataclass(frozen=True)
class Window:
    """One column of time: [start, end] s; ``zoom_after``: fit the y axis to the values after
    this time (a steady-state zoom); ``kind``: "transient", "whole" or "switching"."""

    start: float
    end: float
    title: str
    kind: str
    zoom_after: float | None = None


def sampled_control(ds: xr.Dataset) -> bool:
    """True when the run's controller is sampled (a zero-order hold)."""
    s = scenario_of(ds)
    return s is not None and s.sim.control == "sampled"


# logged variables that a sampled controller holds between its instants: the inputs (the
# engine logs the held value at each sample, so the value at t holds until the next sample)
HELD_VARIABLES = ("u",)


def held(ds: xr.Dataset, var: str) -> bool:
    """True when ``var`` of this run is a zero-order-hold signal, drawn as a staircase."""
    return var in HELD_VARIABLES and sampled_control(ds)


def transient_end(ds: xr.Dataset) -> float:
    """The end of the transient panel: the smallest of :data:`TRANSIENT_CHOICES` that holds
    1.2 times the time after which every position error stays within :data:`SETTLED` of its
    largest deviation from its end value."""
    t = ds["time"].values
    if t.size < 3 or "position_error" not in ds:
        return TRANSIENT_CHOICES[-1]
    e = ds["position_error"].values.reshape(t.size, -1)
    dev = np.abs(e - e[-1])
    big = dev > SETTLED * np.nanmax(dev, axis=0, initial=0.0)
    moving = np.nonzero(big.any(axis=1))[0]
    settle = float(t[moving[-1]]) if moving.size else 0.0
    return next((c for c in TRANSIENT_CHOICES if c >= 1.2 * settle), TRANSIENT_CHOICES[-1])


def time_windows(ds: xr.Dataset, *, switching: bool = False) -> list[Window]:
    """The columns of a run's time series: the transient and the whole run (zoomed to after
    the transient) when the run is more than twice the transient, else the whole run; with
    ``switching`` and sampled control, a 0.2 s window after the transient too."""
    t = ds["time"].values
    t_end = float(t[-1]) if t.size else 0.0
    tr = transient_end(ds)
    if t_end > 2.0 * tr:
        cols = [Window(0.0, tr, f"transient, first {tr:g} s", "transient"),
                Window(0.0, t_end, f"whole run, y zoomed to t ≥ {tr:g} s", "whole", tr)]
    else:
        cols = [Window(0.0, t_end, "whole run", "whole")]
        tr = 0.0
    if switching and sampled_control(ds) and t_end > 4.0 * SWITCHING_WINDOW:
        start = round(min(t_end - SWITCHING_WINDOW, max(tr, 0.5 * t_end)), 1)
        cols.append(Window(start, start + SWITCHING_WINDOW,
                           f"{1000 * SWITCHING_WINDOW:.0f} ms at t = {start:g} s: the switching",
                           "switching", start))
    return cols


def window_figure(ds: xr.Dataset, rows: int, *, switching: bool = False,
                  row_height: float = 1.7) -> tuple[Figure, np.ndarray, list[Window]]:
    """A figure of ``rows`` panels per column of :func:`time_windows`, columns titled."""
    windows = time_windows(ds, switching=switching)
    width = {1: 7.2, 2: 8.4, 3: 10.0}[len(windows)]
    ratios = [0.75 if w.kind == "switching" else 1.0 for w in windows]
    fig, axes = panel_figure(rows, len(windows), width=width, row_height=row_height,
                             sharex="col", width_ratios=ratios)
    for ax, w in zip(axes[0], windows, strict=True):
        ax.set_title(w.title, loc="left", fontsize=8, color="#333333", pad=3)
    for col, w in enumerate(windows):
        # a little room left of t = 0 so a spike at the first sample clears the spine
        lead = 0.0 if w.kind == "switching" else 0.01 * (w.end - w.start)
        for ax in axes[:, col]:
            ax.set_xlim(w.start - lead, w.end)
    return fig, axes, windows


def unzoomed_titles(axes_row, windows) -> None:
    """Column titles that say "whole run" alone, for a row whose y axis is not zoomed (a log
    scale spans the steady state already)."""
    for ax, w in zip(axes_row, windows, strict=True):
        if w.zoom_after is not None and w.kind == "whole":
            ax.set_title("whole run", loc="left", fontsize=8, color="#333333", pad=3)


def _span(t: np.ndarray, start: float, end: float) -> slice:
    """The samples of [start, end], one more on each side (lines reach the axes' edges)."""
    i0 = max(int(np.searchsorted(t, start, side="left")) - 1, 0)
    i1 = min(int(np.searchsorted(t, end, side="right")) + 1, t.size)
    return slice(i0, i1)


def plot_columns(axes_row, windows, t: np.ndarray, values: np.ndarray, labels=None, *,
                 styles=None, steps: bool = False, **kw) -> None:
    """``values`` (T, k) in every column of a row, one line per series (quad colours and line
    styles unless ``styles`` gives a dict per series); ``labels`` go on the first column.

    ``steps``: a zero-order-hold signal, drawn as a staircase (each sample holds until the
    next) in every column that draws each of its samples (the switching window); a column of
    more samples than :data:`COLUMN_POINTS` is drawn as their min/max envelope, where a hold
    is narrower than a pixel (and a staircase of a chattering input would cost megabytes of
    vector figure for nothing to see).
    """
    values = values[:, None] if values.ndim == 1 else values
    for col, (ax, w) in enumerate(zip(axes_row, windows, strict=True)):
        sl = _span(t, w.start, w.end)
        tt, vv = decimate(t[sl], values[sl], COLUMN_POINTS)
        held = steps and sl.stop - sl.start <= COLUMN_POINTS
        for i in range(values.shape[1]):
            style = dict(styles[i]) if styles is not None else quad_style(i)
            style.update({"drawstyle": "steps-post", **kw} if held else kw)
            label = labels[i] if labels is not None and col == 0 else None
            ax.plot(tt[:, i], vv[:, i], label=label, **style)


def zoom_columns(axes_row, windows, t: np.ndarray, values: np.ndarray, include=()) -> None:
    """Fit the y axis of every zoomed column to ``values`` after its ``zoom_after`` (and to
    the reference values in ``include``, e.g. a static tension), with a margin and at least
    :data:`MIN_ZOOM` of the run's largest magnitude (a value that settles reads as a value,
    not as 1e-15 noise), so a steady value sits inside the frame, not on its edge; columns
    without a zoom keep matplotlib's limits."""
    finite = values[np.isfinite(values)]
    floor = MIN_ZOOM * float(np.abs(finite).max()) if finite.size else 0.0
    for ax, w in zip(axes_row, windows, strict=True):
        if w.zoom_after is None:
            continue
        after = values[(t >= w.zoom_after) & (t <= w.end)]
        after = after[np.isfinite(after)]
        if after.size == 0:
            continue
        lo = min(float(after.min()), *include) if include else float(after.min())
        hi = max(float(after.max()), *include) if include else float(after.max())
        if hi - lo < 2.0 * floor:
            mid = 0.5 * (hi + lo)
            lo, hi = min(lo, mid - floor), max(hi, mid + floor)
        pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.05
        ax.set_ylim(lo - pad, hi + pad)


def mark_end(axes_row, ds: xr.Dataset) -> None:
    """A dashed red line at the time the run ended early, in every column."""
    if diverged(ds):
        t = float(ds.attrs.get("status_time_s", np.nan))
        if np.isfinite(t):
            for ax in axes_row:
                ax.axvline(t, color="#b00000", lw=0.8, ls="--")


def _mark_columns(phase: str, windows) -> list[int]:
    """A peak goes on the transient column (the whole run where there is none), a steady
    value on the whole run."""
    kinds = [w.kind for w in windows]
    if phase == "peak" and "transient" in kinds:
        return [kinds.index("transient")]
    return [kinds.index("whole")]


def draw_paper_marks(ds: xr.Dataset, figure: str, axes: np.ndarray, windows) -> bool:
    """The paper's values of ``figure`` for this run, each on its row: a peak on the first
    column, a steady value on the whole run; a band for a range, a line for one value, each
    labelled. Returns True when one was drawn."""
    drawn = False
    for mark in paper_marks(ds, figure):
        for col in _mark_columns(mark.phase, windows):
            ax = axes[mark.panel, col]
            if mark.high > mark.low:
                ax.axhspan(mark.low, mark.high, color=PAPER_COLOR, alpha=0.16, lw=0)
                y = mark.high
            else:
                ax.axhline(mark.low, color=PAPER_COLOR, lw=1.1, ls=(0, (4, 2)))
                y = mark.low
            ax.text(0.99, y, mark.label, transform=blended_transform_factory(ax.transAxes,
                                                                           ax.transData),
                    ha="right", va="bottom", fontsize=7, color=PAPER_COLOR, clip_on=True)
            drawn = True
            lo, hi = ax.get_ylim()
            lo, hi = min(lo, mark.low), max(hi, mark.high)
            room = 0.15 * (hi - lo)             # the label above the top mark stays inside
            ax.set_ylim(lo, max(hi, y + room))
    return drawn
