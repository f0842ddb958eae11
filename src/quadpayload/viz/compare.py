"""Overlays of several runs in the time columns of :mod:`quadpayload.viz.timeaxes`: one row per
component of a logged quantity, colour = run (its controller's colour,
``style.CONTROLLER_COLORS``), line style = quad (:func:`comparison_figure`); and the team's
measures of the controllers that carry the payload, one line per run (:func:`carrying_figure`):
the payload's error, the closest distance between two quads against the safety distance, the
largest and the smallest cable tension.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from quadpayload.sim.neighbours import per_sample
from quadpayload.viz.formation import SAFETY_SPANS, safety_distance
from quadpayload.viz.presentation import controller_look, diverged
from quadpayload.viz.style import (
    ANGLE_LABELS,
    AXIS_LABELS,
    EXTRA_COLORS,
    FORMATS,
    INPUT_LABELS,
    QUAD_STYLES,
    SAFETY_COLOR,
    TIME_LABEL,
    finish,
    header,
    log_axis,
    save_figure,
    styled,
)
from quadpayload.viz.timeaxes import (
    held,
    plot_columns,
    unzoomed_titles,
    window_figure,
    zoom_columns,
)

# quantity -> (logged variable, axis label per component, what the title calls it)
COMPARISONS = {
    "position_error": ("position_error", AXIS_LABELS, "position errors, desired - actual"),
    "inputs": ("u", INPUT_LABELS, "control inputs"),
    "attitude_error": ("attitude_error", ANGLE_LABELS, "attitude errors"),
    "lyapunov": ("lyapunov", ("V = Σ s_k² / 2 [mixed]",), "Lyapunov function of eq. 16"),
    "tension": ("tension", ("cable tension T [N]",), "cable tensions"),
}
LYAPUNOV_FLOOR = 1e-10   # V below this is drawn on it (labelled)
# the team's measures of the controllers that carry the payload (P2): :func:`carrying_figure`
CARRYING = "payload"
CARRYING_VARIABLES = ("position", "payload_position", "payload_position_d", "tension")
CARRYING_LABELS = ("payload error |e_L| [m]", "closest quad-quad [m]",
                   "largest tension [N]", "smallest tension [N]")
# line styles of the runs of one controller kind, in the order they come
VARIANT_STYLES = ("-", "--", ":", "-.")


def comparison_names(datasets: dict[str, xr.Dataset]) -> list[str]:
    """The quantities of :data:`COMPARISONS` (and :data:`CARRYING`) that every one of
    ``datasets`` logs."""
    names = []
    for name in (*COMPARISONS, CARRYING):
        if all(v in ds for ds in datasets.values() for v in comparison_variables(name)):
            names.append(name)
    return names


def comparison_variables(name: str) -> tuple[str, ...]:
    """The logged variables the comparison ``name`` reads (what a task loads)."""
    return CARRYING_VARIABLES if name == CARRYING else (COMPARISONS[name][0],)


def closest_distance(positions: np.ndarray) -> np.ndarray:
    """(T,) m: at every sample, the smallest distance between two quads of the team
    (``positions`` (T, N, 3) m; infinite for fewer than two quads)."""
    out = np.full(positions.shape[0], np.inf)
    if positions.shape[1] >= 2:
        for start, d in per_sample(positions):
            out[start:start + len(d)] = d.min(axis=1)
    return out


def carrying_measures(ds: xr.Dataset) -> np.ndarray:
    """(T, 4): the norm of the payload's position error [m], the closest distance between two
    quads [m], the largest and the smallest cable tension [N], per sample."""
    error = np.linalg.norm(ds["payload_position_d"].values - ds["payload_position"].values,
                           axis=-1)
    tension = ds["tension"].values
    return np.stack([error, closest_distance(ds["position"].values), tension.max(axis=1),
                     tension.min(axis=1)], axis=1)


def _run_color(ds: xr.Dataset, k: int, used: set) -> str:
    """The run's controller colour, or a spare one where it has none or it is taken."""
    c = controller_look(ds.attrs.get("controller", "")).color
    if c is None or c in used:
        c = EXTRA_COLORS[k % len(EXTRA_COLORS)]
    used.add(c)
    return c


@styled
def comparison_figure(datasets: dict[str, xr.Dataset], name: str, *, title: str = "") -> Figure:
    """Several runs overlaid on one row per component of ``name`` (a key of
    :data:`COMPARISONS`), in the time columns of the first run (transient beside the whole
    run; a 0.2 s window for inputs of sampled runs): colour = run (controller), line style =
    quad."""
    if name == CARRYING:
        return carrying_figure(datasets, title=title)
    var, labels, what = COMPARISONS[name]
    rows = len(labels)
    first = next(iter(datasets.values()))
    fig, axes, windows = window_figure(first, rows, switching=name == "inputs",
                                       row_height=1.75 if rows > 1 else 2.7)
    used: set = set()
    n_max = 0
    run_handles = []
    arrays = []
    for k_run, (label, ds) in enumerate(datasets.items()):
        color = _run_color(ds, k_run, used)
        run_handles.append(Line2D([], [], color=color, lw=1.6, label=label))
        t = ds["time"].values
        arr = ds[var].values
        if arr.ndim == 2:
            arr = arr[:, :, None]
        if name == "lyapunov":
            arr = np.maximum(arr, LYAPUNOV_FLOOR)
        n = arr.shape[1]
        n_max = max(n_max, n)
        styles = [{"color": color, "ls": QUAD_STYLES[i % len(QUAD_STYLES)]} for i in range(n)]
        for r in range(rows):
            plot_columns(axes[r], windows, t, arr[:, :, r], None, styles=styles, lw=0.9,
                         alpha=0.85, steps=held(ds, var))
            if diverged(ds):
                ts = float(ds.attrs.get("status_time_s", np.nan))
                if np.isfinite(ts):
                    for ax in axes[r]:
                        ax.axvline(ts, color=color, lw=0.7, ls="--")
        arrays.append((t, arr))
    for r in range(rows):
        row = axes[r]
        row[0].set_ylabel(labels[r])
        if name == "lyapunov":
            for ax in row:
                log_axis(ax)
                ax.axhline(LYAPUNOV_FLOOR, color="#666666", lw=0.8, ls=":")
            row[0].text(0.01, LYAPUNOV_FLOOR, f"floor {LYAPUNOV_FLOOR:.0e}: smaller values "
                        "drawn on it", transform=row[0].get_yaxis_transform(), fontsize=7,
                        color="#444444", va="bottom")
            unzoomed_titles(row, windows)
            continue
        t0 = arrays[0][0]
        same_time = all(t.shape == t0.shape for t, _ in arrays)
        if same_time:
            zoom_columns(row, windows, t0, np.concatenate([a[:, :, r] for _, a in arrays], 1))
        if name != "tension":
            for ax in row:
                ax.axhline(0.0, color="k", lw=0.4, alpha=0.5)
    for ax in axes[-1]:
        ax.set_xlabel(TIME_LABEL)
    quad_handles = [Line2D([], [], color="#333333", lw=0.9, ls=QUAD_STYLES[i % len(QUAD_STYLES)],
                           label=f"quad {i + 1}" + (" (leader)" if i == 0 else ""))
                    for i in range(n_max)]
    handles = run_handles + quad_handles
    bad = [f"{lab}: {ds.attrs.get('status_message', '')}" for lab, ds in datasets.items()
           if diverged(ds)]
    sub = "colour = run (controller), line style = quad" + ("; " + "; ".join(bad) if bad else "")
    header(fig, f"{title + ': ' if title else ''}{what}, {len(datasets)} runs overlaid", sub,
           diverged=bool(bad), handles=handles, labels=[x.get_label() for x in handles])
    return fig


def _run_styles(datasets: dict[str, xr.Dataset]) -> list[dict]:
    """Colour and line style per run: its controller's colour (a spare one for a kind without
    one), and a line style per run of the same kind."""
    used: dict[str, int] = {}
    spares: dict[str, str] = {}
    out = []
    for ds in datasets.values():
        kind = str(ds.attrs.get("controller", ""))
        color = controller_look(kind).color
        if color is None:
            color = spares.setdefault(kind, EXTRA_COLORS[len(spares) % len(EXTRA_COLORS)])
        k = used.get(kind, 0)
        used[kind] = k + 1
        out.append({"color": color, "ls": VARIANT_STYLES[k % len(VARIANT_STYLES)]})
    return out


@styled
def carrying_figure(datasets: dict[str, xr.Dataset], *, title: str = "") -> Figure:
    """The controllers that carry the payload, one line per run (colour = controller, line
    style = a further run of the same controller), in the time columns of the first run:
    the payload's position error, the closest distance between two quads of the team with
    the safety distance (``formation.safety_distance``), the largest and the smallest cable
    tension (zero: a slack cable)."""
    first = next(iter(datasets.values()))
    fig, axes, windows = window_figure(first, len(CARRYING_LABELS), row_height=1.6)
    styles = _run_styles(datasets)
    measured = {label: (ds["time"].values, carrying_measures(ds)) for label, ds in
                datasets.items()}
    for (label, ds), style in zip(datasets.items(), styles, strict=True):
        t, values = measured[label]
        for r in range(len(CARRYING_LABELS)):
            plot_columns(axes[r], windows, t, values[:, r], [label] if r == 0 else None,
                         styles=[style], lw=1.0)
            if diverged(ds):
                ts = float(ds.attrs.get("status_time_s", np.nan))
                if np.isfinite(ts):
                    for ax in axes[r]:
                        ax.axvline(ts, color=style["color"], lw=0.7, ls="--")
    safeties = sorted({v for v in (safety_distance(ds) for ds in datasets.values())
                       if v is not None})
    for k, d in enumerate(safeties):
        for ax in axes[1]:
            ax.axhline(d, color=SAFETY_COLOR, lw=1.0, ls=":",
                       label=f"safety {SAFETY_SPANS:g} l = {d:.2f} m" if k == 0 else None)
    t_all = np.concatenate([t for t, _ in measured.values()])
    for r in range(len(CARRYING_LABELS)):
        v_all = np.concatenate([v[:, r] for _, v in measured.values()])
        zoom_columns(axes[r], windows, t_all, v_all,
                     include=(safeties[0],) if r == 1 and safeties else ())
        axes[r, 0].set_ylabel(CARRYING_LABELS[r])
    for ax in axes[3]:
        ax.axhline(0.0, color="k", lw=0.4, alpha=0.5)
    closest = {label: float(np.nanmin(v[:, 1], initial=np.inf)) for label, (_, v) in
               measured.items()}
    below = [f"{lab} {d:.2f} m" for lab, d in closest.items() if safeties and d < safeties[0]]
    sub = "colour = controller, line style = another run of the same controller; "
    sub += ("closer than the safety distance: " + ", ".join(below) if below else
            "no run brings two quads closer than the safety distance") if safeties else ""
    bad = [f"{lab}: {ds.attrs.get('status_message', '')}" for lab, ds in datasets.items()
           if diverged(ds)]
    sub += "; " + "; ".join(bad) if bad else ""
    return finish(fig, axes, f"{title + ': ' if title else ''}payload error, closest quads "
                  f"and cable tensions, {len(datasets)} runs", sub, diverged=bool(bad), ncol=3)


def write_comparison_figures(datasets: dict[str, xr.Dataset], out_dir: str | Path, prefix: str,
                             *, title: str = "", formats: Sequence[str] = FORMATS,
                             names: Sequence[str] | None = None) -> list[Path]:
    """Overlays of several runs per quantity as ``out_dir/<prefix>_<quantity>.<fmt>``."""
    written: list[Path] = []
    for name in names or comparison_names(datasets):
        fig = comparison_figure(datasets, name, title=title)
        written += save_figure(fig, Path(out_dir) / f"{prefix}_{name}", formats)
        fig.clear()
    return written
