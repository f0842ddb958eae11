"""The formation's shape and the cables, which the paper never shows: a top-down x-y view in
the frame that moves with the leader's desired position (quads, payload and cables at a few
instants over the design polygon, eqs. 3-7), the distance of every quad to its nearest
neighbour with the design distance and a safety line, the cable tensions with slack intervals
shaded and the static tension, the cable angles from the vertical with the design angle, and
the payload's position error (P2).

The safety line is 4 l (l the arm length, centre to rotor): two quads whose centres are closer
than two quad spans have less than one span of clearance between their rotors.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from quadpayload.sim.metrics import SAFETY_ARM_LENGTHS
from quadpayload.sim.metrics import safety_distance as metric_safety_distance
from quadpayload.viz.presentation import (
    describe,
    diverged,
    quad_names,
    run_label,
    scenario_of,
)
from quadpayload.viz.style import (
    AXIS_LABELS,
    DESIGN_COLOR,
    PAYLOAD_COLOR,
    QUAD_COLORS,
    SAFETY_COLOR,
    TIME_LABEL,
    finish,
    header,
    new_figure,
    stride,
    styled,
)
from quadpayload.viz.timeaxes import (
    mark_end,
    plot_columns,
    transient_end,
    window_figure,
    zoom_columns,
)

SAFETY_SPANS = SAFETY_ARM_LENGTHS   # the safety distance in arm lengths (module docstring)
SNAPSHOT_APART = 0.3   # m: snapshots closer than this to a kept one are left out


def nearest_distance(positions: np.ndarray) -> np.ndarray:
    """(T, N) distance of every quad to its nearest other quad, m; ``positions`` (T, N, 3)."""
    diff = positions[:, :, None, :] - positions[:, None, :, :]
    d = np.linalg.norm(diff, axis=-1)
    n = positions.shape[1]
    d[:, np.arange(n), np.arange(n)] = np.inf
    return d.min(axis=2)


def cable_angles(positions: np.ndarray, payload: np.ndarray) -> np.ndarray:
    """(T, N) angle of every cable from the vertical, degrees (quad above the payload: < 90)."""
    d = positions - payload[:, None, :]
    length = np.maximum(np.linalg.norm(d, axis=-1), 1e-12)
    return np.degrees(np.arccos(np.clip(d[..., 2] / length, -1.0, 1.0)))


def safety_distance(ds: xr.Dataset) -> float | None:
    """:data:`SAFETY_SPANS` arm lengths of the run's quadrotor (None without a scenario)."""
    s = scenario_of(ds)
    return metric_safety_distance(s.quadrotor.arm_length) if s is not None else None


def _instants(t: np.ndarray, rel: np.ndarray, closest: float, transient: float) -> list[int]:
    """Sample indices of the snapshots, in time order: the end, the start, the closest
    approach, the transient's end and a quarter and half of it, each kept only where the
    formation (``rel``, (T, N, 2) m) differs by more than :data:`SNAPSHOT_APART` from every
    snapshot kept before it (a steady formation is drawn once)."""
    if t.size == 0:
        return []
    kept: list[int] = []
    for v in (float(t[-1]), 0.0, closest, transient, 0.25 * transient, 0.5 * transient):
        j = int(np.argmin(np.abs(t - v)))
        if all(np.abs(rel[j] - rel[k]).max() > SNAPSHOT_APART for k in kept):
            kept.append(j)
    return sorted(kept)


def _relative(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """Quad x-y positions (T, N, 2) relative to the leader's desired position, and it (T, 2)."""
    origin = ds["position_d"].values[:, 0, :2]
    return ds["position"].values[..., :2] - origin[:, None, :], origin


def _top_down(ax, ds: xr.Dataset, closest: float, transient: float) -> None:
    """Quads, payload and cables at a few instants (:func:`_instants`) relative to the
    leader's desired position, the design polygon, and the quads' paths (faint)."""
    rel, origin = _relative(ds)
    t = ds["time"].values
    idx = _instants(t, rel, closest, transient)
    design = np.median(ds["position_d"].values[..., :2] - origin[:, None, :], axis=0)
    pay_d = np.median(ds["payload_position_d"].values[:, :2] - origin, axis=0)
    n = rel.shape[1]
    ring = np.vstack([design, design[:1]])
    ax.plot(ring[:, 0], ring[:, 1], color=DESIGN_COLOR, lw=1.2, ls="--", label="design polygon")
    ax.scatter(*pay_d, marker="x", color=DESIGN_COLOR, s=40, zorder=3,
               label="design payload position")
    path = stride(ds["time"].values, 800)
    for i in range(n):
        ax.plot(rel[path, i, 0], rel[path, i, 1], color=QUAD_COLORS[i % len(QUAD_COLORS)],
                lw=0.6, alpha=0.35)
    has_payload = "payload_position" in ds
    if has_payload:
        pay = ds["payload_position"].values[:, :2] - origin
        slack = ds["slack"].values if "slack" in ds else np.zeros(rel.shape[:2])
    for rank, j in enumerate(idx):
        alpha = 0.35 + 0.65 * (rank + 1) / len(idx)
        shape = np.vstack([rel[j], rel[j, :1]])
        ax.plot(shape[:, 0], shape[:, 1], color="k", lw=0.7, alpha=alpha)
        if has_payload:
            for i in range(n):
                ax.plot([pay[j, 0], rel[j, i, 0]], [pay[j, 1], rel[j, i, 1]], color="#777777",
                        lw=0.8, alpha=alpha, ls=":" if slack[j, i] else "-")
            ax.scatter(*pay[j], marker="s", color=PAYLOAD_COLOR, s=18, alpha=alpha, zorder=4)
        for i in range(n):
            ax.scatter(*rel[j, i], color=QUAD_COLORS[i % len(QUAD_COLORS)], s=22, alpha=alpha,
                       zorder=5, edgecolors="white", linewidths=0.4)
        top = rel[j, int(np.argmax(rel[j, :, 1]))]
        ax.annotate(f"{t[j]:.1f} s", top, xytext=(4, 4), textcoords="offset points",
                    fontsize=7, color="#222222")
    if has_payload:
        ax.plot([], [], color="#777777", lw=0.8, label="cables (dotted: slack)")
        ax.scatter([], [], marker="s", color=PAYLOAD_COLOR, s=18, label="payload")
    ax.plot([], [], color="k", lw=0.7, label="formation at the instants (later: darker)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x - x_d,leader [m]")
    ax.set_ylabel("y - y_d,leader [m]")
    ax.set_title("top-down, frame of the leader's desired position", loc="left", fontsize=8,
                 color="#333333", pad=3)


@styled
def formation_figure(ds: xr.Dataset) -> Figure:
    """The formation's shape (top-down, several instants) and the nearest-neighbour distance
    of every quad over the transient and the whole run, with the design and safety lines."""
    fig = new_figure((9.6, 5.4))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.15), hspace=0.42, wspace=0.28)
    fig.subplots_adjust(left=0.08, right=0.985, bottom=0.1)
    ax_xy = fig.add_subplot(grid[:, 0])
    t, names = ds["time"].values, quad_names(ds)
    nearest = nearest_distance(ds["position"].values)
    design = np.unique(np.round(np.median(nearest_distance(ds["position_d"].values), axis=0),
                                3))
    flat = np.where(np.isfinite(nearest), nearest, np.inf)
    j_min = int(np.unravel_index(np.argmin(flat), flat.shape)[0]) if flat.size else 0
    d_min = float(flat.min()) if flat.size else np.nan
    tr = transient_end(ds)
    _top_down(ax_xy, ds, float(t[j_min]) if t.size else 0.0, tr)
    t_end = float(t[-1]) if t.size else 0.0
    spans = [(0.0, tr, f"nearest quad, first {tr:g} s"), (0.0, t_end, "nearest quad, whole run")]
    if t_end <= 2.0 * tr:
        spans = spans[1:]
        grid = fig.add_gridspec(1, 2, width_ratios=(1.0, 1.15), wspace=0.28)
    safety = safety_distance(ds)
    axes = []
    for r, (a, b, title) in enumerate(spans):
        ax = fig.add_subplot(grid[r, 1])
        axes.append(ax)
        plot_columns([ax], [_Span(a, b)], t, nearest, names)
        ax.set_xlim(a, b)
        for k, d in enumerate(design):
            ax.axhline(d, color=DESIGN_COLOR, lw=1.0, ls="--",
                       label=f"design {', '.join(f'{v:.2f}' for v in design)} m" if k == 0
                       else None)
        if safety is not None:
            ax.axhline(safety, color=SAFETY_COLOR, lw=1.0, ls=":",
                       label=f"safety {SAFETY_SPANS:g} l = {safety:.2f} m (1 span clearance)")
        if np.isfinite(d_min) and a <= t[j_min] <= b:
            ax.plot(t[j_min], d_min, "o", color=SAFETY_COLOR, ms=4)
            right = t[j_min] > a + 0.6 * (b - a)      # the label stays inside the panel
            ax.annotate(f"closest {d_min:.2f} m at {t[j_min]:.1f} s", (t[j_min], d_min),
                        xytext=(-6 if right else 6, -10), textcoords="offset points",
                        fontsize=7, color=SAFETY_COLOR, ha="right" if right else "left")
        ax.set_ylim(bottom=0.0)
        ax.set_ylabel("distance [m]")
        ax.set_title(title, loc="left", fontsize=8, color="#333333", pad=3)
        mark_end([ax], ds)
    axes[-1].set_xlabel(TIME_LABEL)
    handles, labels = [], []
    for ax in (axes[0], ax_xy):
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    header(fig, f"{run_label(ds)}: formation shape and distances", describe(ds),
           diverged=diverged(ds), handles=handles, labels=labels, ncol=4)
    return fig


class _Span:
    """A time window for :func:`timeaxes.plot_columns` (start and end alone)."""

    def __init__(self, start: float, end: float):
        self.start, self.end = start, end


def _shade_slack(row, t: np.ndarray, slack: np.ndarray) -> None:
    """Every quad's slack intervals shaded in its colour over the panel's height."""
    for ax in row:
        for i in range(slack.shape[1]):
            if slack[:, i].any():
                ax.fill_between(t, 0.0, 1.0, where=slack[:, i] > 0, step="mid", lw=0,
                                color=QUAD_COLORS[i % len(QUAD_COLORS)], alpha=0.16,
                                transform=ax.get_xaxis_transform())


@styled
def cable_figure(ds: xr.Dataset) -> Figure:
    """Cable tensions (with the static tension m_L g / (N cos alpha^d)) and the cables'
    angles from the vertical (with alpha^d), slack intervals shaded (P2)."""
    fig, axes, windows = window_figure(ds, 2, row_height=2.1)
    t, names = ds["time"].values, quad_names(ds)
    tension = ds["tension"].values
    slack = ds["slack"].values if "slack" in ds else np.zeros(tension.shape, dtype=np.int8)
    s = scenario_of(ds)
    static = alpha_d = None
    if s is not None:
        static = s.payload.mass * s.quadrotor.gravity / (s.formation.n * np.cos(s.formation.alpha))
        alpha_d = float(np.degrees(s.formation.alpha))
    plot_columns(axes[0], windows, t, tension, names)
    zoom_columns(axes[0], windows, t, tension, include=() if static is None else (static,))
    extra = []
    if static is not None:
        for ax in axes[0]:
            ax.axhline(static, color=DESIGN_COLOR, lw=1.0, ls="--")
        extra.append((Line2D([], [], color=DESIGN_COLOR, lw=1.0, ls="--"),
                      f"static m_L g / (N cos α^d) = {static:.2f} N; "
                      f"design α^d = {alpha_d:.1f}°"))
    axes[0, 0].set_ylabel("cable tension T [N]")
    if "payload_position" in ds:
        angle = cable_angles(ds["position"].values, ds["payload_position"].values)
        plot_columns(axes[1], windows, t, angle, names)
        zoom_columns(axes[1], windows, t, angle, include=() if alpha_d is None else (alpha_d,))
        if alpha_d is not None:
            for ax in axes[1]:
                ax.axhline(alpha_d, color=DESIGN_COLOR, lw=1.0, ls="--")
    axes[1, 0].set_ylabel("cable angle from\nthe vertical [deg]")
    for row in axes:
        _shade_slack(row, t, slack)
        mark_end(row, ds)
    if slack.any():
        extra.append((Patch(color="#888888", alpha=0.3), "slack (shaded in the quad's colour)"))
    share = ", ".join(f"{100.0 * v:.0f}" for v in slack.mean(axis=0)) if t.size else "-"
    return finish(fig, axes, f"{run_label(ds)}: cable tensions and angles",
                  describe(ds) + f"; slack {share} % of the time (quads 1..{len(names)})",
                  diverged=diverged(ds), extra=extra)


@styled
def payload_errors(ds: xr.Dataset) -> Figure:
    """The payload's position error, desired (eqs. 3-7) - actual (P2)."""
    fig, axes, windows = window_figure(ds, 3, row_height=1.6)
    t = ds["time"].values
    err = ds["payload_position_d"].values - ds["payload_position"].values
    style = [{"color": PAYLOAD_COLOR, "ls": "-"}]
    for k in range(3):
        row = axes[k]
        plot_columns(row, windows, t, err[:, k], ["payload"], styles=style)
        zoom_columns(row, windows, t, err[:, k])
        row[0].set_ylabel("payload " + AXIS_LABELS[k])
        for ax in row:
            ax.axhline(0.0, color="k", lw=0.5, alpha=0.5)
        mark_end(row, ds)
    return finish(fig, axes, f"{run_label(ds)}: payload position error, desired - actual",
                  describe(ds) + "; desired: eqs. 3-7, L cos α^d under the design polygon",
                  diverged=diverged(ds))

