"""Overlays of several runs, one row per component of a logged quantity, in the time columns
of :mod:`quadpayload.viz.timeaxes`: colour = run (its controller's colour from
``presentation.CONTROLLER_LOOKS``), line style = quad.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from quadpayload.viz.presentation import controller_look, diverged
from quadpayload.viz.style import (
    ANGLE_LABELS,
    AXIS_LABELS,
    EXTRA_COLORS,
    FORMATS,
    INPUT_LABELS,
    QUAD_STYLES,
    TIME_LABEL,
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


def comparison_names(datasets: dict[str, xr.Dataset]) -> list[str]:
    """The quantities of :data:`COMPARISONS` that every one of ``datasets`` logs."""
    names = []
    for name, (var, _, _) in COMPARISONS.items():
        if all(var in ds for ds in datasets.values()):
            names.append(name)
    return names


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
