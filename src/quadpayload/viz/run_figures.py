"""The figures of one run, from its result dataset (``Result.to_dataset()`` or
``load_result``): the paper's figure set of section 4 (position errors, inputs, attitude errors,
3D trajectories, network weight norms; the paper's numbers per controller are in
``presentation.CONTROLLER_LOOKS``) and figures the paper lacks: the controller's model of the
lumped dynamics against the truth (errata R12, identifiability: the network learns
``a31 f4 + a33 f5``, not f4 alone), the sliding surfaces with the Lyapunov function of eq. 16
(:mod:`quadpayload.viz.model_figures`), and the formation's shape, the cables and the payload
error (:mod:`quadpayload.viz.formation`). Time series are drawn in the columns of
:mod:`quadpayload.viz.timeaxes` (transient beside the whole run).

Every figure function takes the dataset and returns a :class:`matplotlib.figure.Figure`;
:func:`write_run_figures` draws and saves them one at a time.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from quadpayload.sim.metrics import demand_outside, feasibility_block, feasibility_text
from quadpayload.sim.results import rotor_demand
from quadpayload.viz.formation import cable_figure, formation_figure, payload_errors
from quadpayload.viz.model_figures import lumped_dynamics, lyapunov, sliding_surfaces
from quadpayload.viz.presentation import (
    controller_look,
    describe,
    diverged,
    panel_refs,
    paper_ref,
    quad_names,
    run_label,
    scenario_of,
)
from quadpayload.viz.scene import run_scene
from quadpayload.viz.style import (
    ANGLE_LABELS,
    AXIS_LABELS,
    FORMATS,
    INPUT_LABELS,
    OUTPUT_COLORS,
    PAYLOAD_COLOR,
    SAFETY_COLOR,
    decimate,
    finish,
    header,
    log_axis,
    new_figure,
    panel_figure,
    panel_label,
    quad_style,
    save_figure,
    stride,
    styled,
)
from quadpayload.viz.timeaxes import (
    PAPER_HANDLE,
    draw_paper_marks,
    held,
    mark_end,
    plot_columns,
    window_figure,
    zoom_columns,
)


def _time(ds: xr.Dataset) -> np.ndarray:
    return ds["time"].values


def _error_panels(ds: xr.Dataset, var: str, labels: Sequence[str], what: str) -> Figure:
    """Three rows of a (time, quad, 3) error variable, one line per quad, in the columns of
    ``timeaxes.time_windows``; the paper's values where it reports them."""
    fig, axes, windows = window_figure(ds, 3, row_height=1.75)
    t, names = _time(ds), quad_names(ds)
    err = ds[var].values
    refs = panel_refs(ds, var, 3)
    for k in range(3):
        row = axes[k]
        plot_columns(row, windows, t, err[:, :, k], names)
        zoom_columns(row, windows, t, err[:, :, k])
        panel_label(row[0], refs[k])
        row[0].set_ylabel(labels[k])
        for ax in row:
            ax.axhline(0.0, color="k", lw=0.5, alpha=0.5)
        mark_end(row, ds)
    extra = [PAPER_HANDLE] if draw_paper_marks(ds, var, axes, windows) else []
    return finish(fig, axes, f"{run_label(ds)}: {what}, desired - actual{paper_ref(ds, var)}",
                  describe(ds), diverged=diverged(ds), extra=extra)


@styled
def position_errors(ds: xr.Dataset) -> Figure:
    """x, y, z position errors e = p_d - p of every quad (paper Figs. 7-9, 14-16, 21-23)."""
    return _error_panels(ds, "position_error", AXIS_LABELS, "position errors")


@styled
def inputs(ds: xr.Dataset) -> Figure:
    """Control inputs u1..u4 of every quad (paper Figs. 10-13, 17-20, 27-30), with a 0.2 s
    window where the control is sampled; a note where the thrust goes negative."""
    fig, axes, windows = window_figure(ds, 4, switching=True, row_height=1.6)
    t, names = _time(ds), quad_names(ds)
    u = ds["u"].values
    refs = panel_refs(ds, "inputs", 4)
    steps = held(ds, "u")
    for k in range(4):
        row = axes[k]
        plot_columns(row, windows, t, u[:, :, k], names, steps=steps)
        zoom_columns(row, windows, t, u[:, :, k])
        panel_label(row[0], refs[k])
        row[0].set_ylabel(INPUT_LABELS[k])
        _mark_peak(row[0], t, u[:, :, k], INPUT_UNITS[k])
        mark_end(row, ds)
    sub = describe(ds)
    if u.size and np.nanmin(u[:, :, 0]) < 0.0:
        for ax in axes[0]:
            ax.axhline(0.0, color="k", lw=0.5, alpha=0.5)
    extra = [PAPER_HANDLE] if draw_paper_marks(ds, "inputs", axes, windows) else []
    note = _mark_infeasible(ds, axes[0])
    if note:
        sub += "; " + note
        extra.append(INFEASIBLE_HANDLE)
    return finish(fig, axes, f"{run_label(ds)}: control inputs{paper_ref(ds, 'inputs')}",
                  sub, diverged=diverged(ds), extra=extra)


INPUT_UNITS = ("N", "N", "N", "N·m")
INFEASIBLE_BAND = 0.07    # the marker's height, a share of the u1 panel
INFEASIBLE_HANDLE = (Patch(color=SAFETY_COLOR, alpha=0.45, lw=0),
                     "rotor demand outside [0, f_max] or u1 < 0")


def _spans(t: np.ndarray, mask: np.ndarray, pixels: int = 1500) -> list[tuple[float, float]]:
    """The (start, width) [s] of the runs of samples where ``mask`` holds, a sample lasting to
    the next; runs closer than 1/``pixels`` of the run merged (a chattering input toggles at
    every sample: one band, not thousands)."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    gap = max((float(t[-1]) - float(t[0])) / pixels, 1.5 * dt)
    breaks = np.flatnonzero(np.diff(t[idx]) > gap)
    first = idx[np.r_[0, breaks + 1]]
    last = idx[np.r_[breaks, idx.size - 1]]
    return [(float(t[a]), float(t[b]) - float(t[a]) + dt) for a, b in zip(first, last,
                                                                        strict=True)]


def _mark_infeasible(ds: xr.Dataset, u1_row) -> str:
    """A red band along the bottom of the u1 panels where the commanded inputs ask a rotor
    for a force outside [0, f_max] or the thrust is negative (metrics.json's
    ``feasibility``), and the sentence that says how often; "" where they never do or the
    run has no scenario."""
    s = scenario_of(ds)
    if s is None or ds.sizes.get("time", 0) == 0:
        return ""
    commanded = ds["u_cmd" if "u_cmd" in ds else "u"].values.astype(float)
    demand, f_max = rotor_demand(s, commanded)
    bad = (demand_outside(demand, f_max) | (commanded[:, :, 0] < 0.0)).any(axis=1)
    if not bad.any():
        return ""
    spans = _spans(_time(ds), bad)
    for ax in u1_row:
        ax.broken_barh(spans, (0.0, INFEASIBLE_BAND), transform=ax.get_xaxis_transform(),
                       color=SAFETY_COLOR, alpha=0.45, lw=0)
    block = feasibility_block(commanded, demand, f_max, s.actuators.model)
    return f"rotor demand (red band): {feasibility_text(block)}"


def _mark_peak(ax, t: np.ndarray, values: np.ndarray, unit: str) -> None:
    """The largest |value| of any quad, marked and labelled on the transient panel (the
    paper's claims are about peaks)."""
    if values.size == 0 or not np.isfinite(values).any():
        return
    j, i = np.unravel_index(np.nanargmax(np.abs(values)), values.shape)
    ax.plot(t[j], values[j, i], "o", ms=3.5, mfc="none", color="k")
    ax.annotate(f"peak {abs(values[j, i]):.3g} {unit} at {t[j]:.2f} s", (t[j], values[j, i]),
                xytext=(8, -4 if values[j, i] > 0 else 4), textcoords="offset points",
                fontsize=7, color="#222222", va="top" if values[j, i] > 0 else "bottom")


@styled
def attitude_errors(ds: xr.Dataset) -> Figure:
    """Roll, pitch, yaw errors of every quad (paper Figs. 24-26, shown there for the NSMC)."""
    return _error_panels(ds, "attitude_error", ANGLE_LABELS, "attitude errors")


@styled
def trajectories_3d(ds: xr.Dataset, *, n_cables: int = 7) -> Figure:
    """3D paths of the quads and of the payload in the frame that follows the leader
    (``viz.scene``: the leader's desired position is the origin, the axes stay parallel to the
    world's), the desired positions, and on the cable plant the cables at a few instants (cf.
    paper Fig. 31, drawn there in the world frame, where the formation is a dot on a path of a
    hundred metres)."""
    fig = new_figure((7.2, 6.0))
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0.02, right=0.92, bottom=0.07)
    scene = run_scene(ds)
    idx = stride(scene.time)
    quads, desired = scene.quads[idx], scene.desired[idx]
    for i, name in enumerate(quad_names(ds)):
        style = quad_style(i)
        ax.plot(quads[:, i, 0], quads[:, i, 1], quads[:, i, 2], lw=1.1, label=name, **style)
        ax.scatter(*quads[0, i], color=style["color"], marker="o", s=14)
        ax.scatter(*quads[-1, i], color=style["color"], marker="^", s=18)
        ax.scatter(*np.median(desired[:, i], axis=0), color=style["color"], marker="+", s=40)
    ax.plot([], [], color="#333333", lw=0, marker="+", label="desired (the design formation)")
    pts = [quads.reshape(-1, 3), desired.reshape(-1, 3)]
    if scene.payload_d is not None:
        pay_d = scene.payload_d[idx]
        ax.scatter(*np.median(pay_d, axis=0), color=PAYLOAD_COLOR, marker="x", s=30,
                   label="payload, desired")
        pts.append(pay_d)
    if scene.payload is not None:
        pay = scene.payload[idx]
        ax.plot(pay[:, 0], pay[:, 1], pay[:, 2], color=PAYLOAD_COLOR, lw=1.3, label="payload")
        ax.scatter(*pay[-1], color=PAYLOAD_COLOR, marker="s", s=16)
        snaps = np.unique(np.linspace(0, idx.size - 1, n_cables).astype(int))
        for j in snaps:
            for i in range(quads.shape[1]):
                ax.plot([quads[j, i, 0], pay[j, 0]], [quads[j, i, 1], pay[j, 1]],
                        [quads[j, i, 2], pay[j, 2]], color="#777777", lw=0.6, alpha=0.8)
        ax.plot([], [], color="#777777", lw=0.6, label="cables (snapshots)")
        pts.append(pay)
    ax.set_xlabel("x - x_d,leader [m]")
    ax.set_ylabel("y - y_d,leader [m]")
    ax.set_zlabel("z - z_d,leader [m]")
    flat = np.vstack(pts)
    flat = flat[np.isfinite(flat).all(1)]
    if flat.size:
        lo, hi = flat.min(0), flat.max(0)
        span = np.maximum(hi - lo, 0.05 * max(float((hi - lo).max()), 1e-6))
        mid = 0.5 * (lo + hi)
        for setter, m, half in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid, 0.52 * span,
                                   strict=True):
            setter(m - half, m + half)
        ax.set_box_aspect(tuple(span), zoom=0.86)
    note = "" if scene.payload is not None else " (P1 has no payload state)"
    header(fig, f"{run_label(ds)}: 3D paths in the leader's frame{paper_ref(ds, 'trajectory')}",
           describe(ds) + note + "; origin = the leader's desired position, axes parallel to "
           "the world's; o start, ^ end", diverged=diverged(ds),
           handles=ax.get_legend_handles_labels()[0],
           labels=ax.get_legend_handles_labels()[1], panel_titles=False)
    return fig


WEIGHT_DECADES = 6.0   # the log axis of the weight norms spans at most this many decades


def weight_floor(norms: np.ndarray) -> float:
    """The floor of the weights' log axis: the decade under nearly every positive norm (its
    1st percentile, which leaves out the first instants of the growth from Θ(0) = 0), at most
    :data:`WEIGHT_DECADES` decades under the largest."""
    positive = norms[np.isfinite(norms) & (norms > 0.0)]
    if positive.size == 0:
        return 1e-6
    top = np.floor(np.log10(positive.max()))
    low = np.floor(np.log10(np.percentile(positive, 1.0)))
    return float(10.0 ** max(low, top - WEIGHT_DECADES))


@styled
def weight_norms(ds: xr.Dataset) -> Figure:
    """Norms of the network's output weights per quad and output on a log axis, down to a
    labelled floor (:data:`WEIGHT_DECADES` under the largest; Θ(0) = 0 is drawn on it) so that
    every output's line is readable beside the largest one (paper Fig. 32, linear there)."""
    names = quad_names(ds)
    n = len(names)
    fig, axes = panel_figure(n, row_height=1.6)
    fig.subplots_adjust(left=0.95 / fig.get_figwidth())
    t = _time(ds)
    th = ds["theta_hat_norm"].values
    floor = weight_floor(th)
    for i in range(n):
        ax = axes[i, 0]
        tt, vv = decimate(t, np.maximum(th[:, i, :], floor))
        for k in range(th.shape[2]):
            ax.plot(tt[:, k], vv[:, k], color=OUTPUT_COLORS[k % len(OUTPUT_COLORS)],
                    label=f"‖Θ{k + 1}‖ (f{k + 1} estimate)")
        log_axis(ax)
        ax.axhline(floor, color="#666666", lw=0.8, ls=":")
        ax.set_ylim(bottom=floor / 3.0)
        ax.set_ylabel(f"{names[i]}\n‖Θk‖ [units of fk]")
        mark_end(axes[i], ds)
    axes[0, 0].text(0.01, floor, f"floor {floor:.0e}: smaller values (Θ(0) = 0) drawn on it",
                    transform=axes[0, 0].get_yaxis_transform(), fontsize=7, color="#444444",
                    va="bottom", ha="left")
    return finish(fig, axes, f"{run_label(ds)}: network weight norms{paper_ref(ds, 'weights')}",
                  describe(ds) + "; Θ(0) = 0; log axis", diverged=diverged(ds), ncol=3)


RUN_FIGURES = {
    "position_error": position_errors,
    "inputs": inputs,
    "attitude_error": attitude_errors,
    "trajectory": trajectories_3d,
    "weights": weight_norms,
    "lumped": lumped_dynamics,
    "surfaces": sliding_surfaces,
    "lyapunov": lyapunov,
    "formation": formation_figure,
    "tension": cable_figure,
    "payload_error": payload_errors,
}


# the logged variable a figure needs, where the run's parts may not log it
FIGURE_NEEDS = {"weights": "theta_hat_norm", "lumped": "lumped_true", "surfaces": "s",
                "lyapunov": "lyapunov", "tension": "tension",
                "payload_error": "payload_position"}


def run_figure_names(ds: xr.Dataset) -> list[str]:
    """The figures that apply to this run: weights only for a controller that learns them (the
    NSMC), tensions and the payload error only on P2, surfaces, the Lyapunov function and
    lumped terms only for a controller that logs them, the formation view for N >= 2."""
    names = []
    for name in RUN_FIGURES:
        if name == "formation" and ds.sizes.get("quad", 0) < 2:
            continue
        if name == "weights" and not controller_look(ds.attrs.get("controller", "")).learns_weights:
            continue
        if name in FIGURE_NEEDS and FIGURE_NEEDS[name] not in ds:
            continue
        names.append(name)
    return names


def run_figure(ds: xr.Dataset, name: str) -> Figure:
    """The figure ``name`` (a key of :data:`RUN_FIGURES`) of one run."""
    if name not in RUN_FIGURES:
        raise ValueError(f"unknown figure '{name}' (known: {', '.join(RUN_FIGURES)})")
    return RUN_FIGURES[name](ds)


def run_figures(ds: xr.Dataset) -> dict[str, Figure]:
    """Every figure of one run, by name (see :data:`RUN_FIGURES`)."""
    return {name: run_figure(ds, name) for name in run_figure_names(ds)}


def write_run_figures(ds: xr.Dataset, out_dir: str | Path, *, prefix: str | None = None,
                      formats: Sequence[str] = FORMATS, names: Sequence[str] | None = None
                      ) -> list[Path]:
    """Draw and save every figure of one run as ``out_dir/<prefix>_<figure>.<fmt>``; one
    figure at a time (built, saved, released). Returns the written paths."""
    prefix = prefix or run_label(ds)
    written: list[Path] = []
    for name in names or run_figure_names(ds):
        fig = run_figure(ds, name)
        written += save_figure(fig, Path(out_dir) / f"{prefix}_{name}", formats)
        fig.clear()
    return written
