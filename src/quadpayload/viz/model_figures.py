"""Figures of what the controller works with, which the paper does not show: the sliding
surfaces of eq. 13 with the Lyapunov function of eq. 16, and the controller's model of the
lumped dynamics per surface against the truth (errata R12, identifiability: the network learns
``a31 f4 + a33 f5``, not f4 alone).

The Lyapunov function is drawn on a log scale down to a labelled floor, ten decades under its
largest value: below that it is numerically zero, and the floor says so instead of an
unexplained 1e-12 baseline.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from quadpayload.viz.presentation import (
    controller_look,
    describe,
    diverged,
    quad_names,
    run_label,
)
from quadpayload.viz.style import (
    LUMPED_LABELS,
    QUAD_COLORS,
    SURFACE_LABELS,
    finish,
    log_axis,
    styled,
)
from quadpayload.viz.timeaxes import (
    mark_end,
    plot_columns,
    unzoomed_titles,
    window_figure,
    zoom_columns,
)

FLOOR_DECADES = 10.0     # the log axis of V spans this many decades under its largest value
V_LABEL = "V, eq. 16 [mixed]"


def lyapunov_floor(v: np.ndarray) -> float:
    """The floor of V's log axis: :data:`FLOOR_DECADES` decades under its largest value."""
    top = float(np.nanmax(v, initial=0.0))
    return 10.0 ** (np.floor(np.log10(top)) - FLOOR_DECADES) if top > 0.0 else 1e-12


def _lyapunov_row(row, windows, t: np.ndarray, v: np.ndarray, names) -> None:
    """V per quad on a log scale, clipped at :func:`lyapunov_floor`, the floor labelled."""
    floor = lyapunov_floor(v)
    plot_columns(row, windows, t, np.maximum(v, floor), names)
    for ax in row:
        log_axis(ax)
        ax.axhline(floor, color="#666666", lw=0.8, ls=":")
        ax.set_ylim(bottom=floor / 3.0)
    row[0].text(0.01, floor, f"floor {floor:.0e}: smaller values drawn on it",
                transform=row[0].get_yaxis_transform(), fontsize=7, color="#444444",
                va="bottom", ha="left")
    row[0].set_ylabel(V_LABEL)


@styled
def sliding_surfaces(ds: xr.Dataset) -> Figure:
    """Sliding surfaces s1..s4 of every quad (eq. 13) and, below, the Lyapunov function
    V = sum_k s_k^2 / 2 of eq. 16 on a log scale; a 0.2 s window where the control is
    sampled (the surfaces chatter with the inputs)."""
    fig, axes, windows = window_figure(ds, 5, switching=True, row_height=1.45)
    t, names = ds["time"].values, quad_names(ds)
    s = ds["s"].values
    for k in range(4):
        row = axes[k]
        plot_columns(row, windows, t, s[:, :, k], names)
        zoom_columns(row, windows, t, s[:, :, k])
        row[0].set_ylabel(SURFACE_LABELS[k])
        for ax in row:
            ax.axhline(0.0, color="k", lw=0.5, alpha=0.5)
        mark_end(row, ds)
    _lyapunov_row(axes[4], windows, t, ds["lyapunov"].values, names)
    mark_end(axes[4], ds)
    return finish(fig, axes, f"{run_label(ds)}: sliding surfaces (eq. 13) and Lyapunov "
                  "function (eq. 16)", describe(ds), diverged=diverged(ds))


@styled
def lyapunov(ds: xr.Dataset) -> Figure:
    """The Lyapunov function V = sum_k s_k^2 / 2 of eq. 16 per quad, log scale."""
    fig, axes, windows = window_figure(ds, 1, row_height=2.6)
    _lyapunov_row(axes[0], windows, ds["time"].values, ds["lyapunov"].values, quad_names(ds))
    unzoomed_titles(axes[0], windows)
    mark_end(axes[0], ds)
    return finish(fig, axes, f"{run_label(ds)}: Lyapunov function of eq. 16", describe(ds),
                  diverged=diverged(ds))


@styled
def lumped_dynamics(ds: xr.Dataset) -> Figure:
    """The controller's model of the lumped dynamics per surface against the truth.

    For the NSMC the model is the network estimate. errata R12, identifiability: outputs that
    share a surface share the regressor, so only the lumped term per surface can be learned
    (e.g. ``a31 f4 + a33 f5``), and that is what is compared here. Colour is the quad, a solid
    line the truth, a dashed one the model.
    """
    fig, axes, windows = window_figure(ds, 4, row_height=1.7)
    t, names = ds["time"].values, quad_names(ds)
    true = ds["lumped_true"].values
    model = ds["lumped_model"].values
    what = controller_look(ds.attrs.get("controller", "")).model
    n = len(names)
    solid = [{"color": QUAD_COLORS[i % len(QUAD_COLORS)], "ls": "-"} for i in range(n)]
    dashed = [{"color": QUAD_COLORS[i % len(QUAD_COLORS)], "ls": "--", "alpha": 0.9}
              for i in range(n)]
    after = t >= min(20.0, 0.5 * t[-1]) if t.size else t
    for k in range(4):
        row = axes[k]
        plot_columns(row, windows, t, true[:, :, k], names, styles=solid)
        plot_columns(row, windows, t, model[:, :, k], None, styles=dashed)
        zoom_columns(row, windows, t, np.concatenate([true[:, :, k], model[:, :, k]], axis=1))
        if t.size > 2 and after.sum() > 1:
            rms = float(np.sqrt(np.mean((model[after, :, k] - true[after, :, k]) ** 2)))
            row[-1].text(0.99, 0.96, f"RMS(model - true) after {t[after][0]:.0f} s: {rms:.3g}",
                         transform=row[-1].transAxes, ha="right", va="top", fontsize=7,
                         color="#333333")
        row[0].set_ylabel(LUMPED_LABELS[k])
        mark_end(row, ds)
    extra = [(Line2D([], [], color="k", lw=1.0), "true (solid)"),
             (Line2D([], [], color="k", lw=1.0, ls="--"), f"{what} (dashed)")]
    return finish(fig, axes, f"{run_label(ds)}: lumped dynamics per surface, {what} vs true "
                  "(R12)", describe(ds) + "; colour = quad, solid = true, dashed = model",
                  diverged=diverged(ds), extra=extra)
