"""The study's tasks, each run in a worker process (or inline with one job): simulate one run,
save it, draw its figures and write its viewer (and, for the runs that have one, a short GIF)
(:func:`run_task`); draw one comparison figure of a group
(:func:`compare_task`); compile or load the kernels on a few steps, timed apart from the run
(:func:`warm_up`).
A task returns plain data (it crosses the process boundary) and never raises for a failed run
or figure: the failure is in what it returns."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from quadpayload.study.reproduce.study import RunSpec


def _error_growth(ds) -> float | None:
    """Max |position error| over the last 20 s divided by that over 20-40 s (None if short)."""
    t = ds["time"].values
    if t.size < 10 or t[-1] < 60.0:
        return None
    e = np.abs(ds["position_error"].values).max(axis=(1, 2))
    mid = e[(t >= 20.0) & (t < 40.0)].max()
    end = e[t >= t[-1] - 20.0].max()
    return float(end / mid) if mid > 0 else None


def extras(ds) -> dict[str, Any]:
    """What the claims and the report read from a run beyond ``metrics.json``: s4(0) per quad,
    the RMS of the lumped-term error and of the true lumped term per surface (worst quad; the
    run and after 20 s), the error growth (:func:`_error_growth`). The surface quantities exist
    only for the controllers built on the sliding surfaces of eq. 13."""
    out: dict[str, Any] = {}
    surfaces = "s" in ds and "lumped_model" in ds
    if ds.sizes["time"] and surfaces:
        out["s4_0"] = [float(v) for v in ds["s"].values[0, :, 3]]
    t = ds["time"].values
    for key, mask in (("", np.ones(t.shape, dtype=bool)), ("_after_20s", t >= 20.0)):
        if surfaces and mask.sum() > 1:
            err = ds["lumped_model"].values[mask] - ds["lumped_true"].values[mask]
            true = ds["lumped_true"].values[mask]
            out[f"lumped_rms_error{key}"] = [float(v) for v in np.sqrt((err**2).mean(0)).max(0)]
            out[f"lumped_rms_true{key}"] = [float(v) for v in np.sqrt((true**2).mean(0)).max(0)]
    out["error_growth"] = _error_growth(ds)
    return out


def _draw(ds, fig_dir: Path, prefix: str, names: Sequence[str] | None,
          formats: Sequence[str]) -> tuple[list[str], list[str]]:
    """Draw a run's figures one by one; a figure that fails is reported, not fatal."""
    from quadpayload.viz.run_figures import run_figure, run_figure_names
    from quadpayload.viz.style import save_figure

    wanted = [n for n in (names or run_figure_names(ds)) if n in run_figure_names(ds)]
    written, problems = [], []
    for name in wanted:
        try:
            fig = run_figure(ds, name)
            paths = save_figure(fig, fig_dir / f"{prefix}_{name}", formats)
            fig.clear()
            written += [f"figures/{p.name}" for p in paths]
        except Exception as exc:  # a broken figure must not lose the run
            problems.append(f"{prefix}_{name}: {type(exc).__name__}: {exc}")
    return written, problems


VIEWER = "view.html"
# the report's animation: the first seconds, where the formation forms, small and slow-paced
REPORT_ANIMATION: dict[str, Any] = {"start": 0.0, "end": 12.0, "speed": 2.0, "fps": 8.0,
                                    "width": 640}
VIEWER_FRAMES = 300   # dense in the transient (viz.scene.adaptive_frame_indices)


def _views(ds, out: Path, spec: RunSpec) -> tuple[list[str], list[str]]:
    """The run's viewer ``<run>/view.html`` and, when ``spec.animation``, the GIF
    ``figures/<run>_animation.gif``; one that fails is reported, not fatal. The viewers load
    the one plotly.js beside the runs (``DIR/plotly.min.js``, :func:`share_plotly_js`)."""
    from quadpayload.viz.animate import write_animation
    from quadpayload.viz.viewer import PLOTLY_JS, write_view

    written, problems = [], []
    jobs = [(f"{spec.run_id}/{VIEWER}",
             lambda path: write_view(ds, path, max_frames=VIEWER_FRAMES,
                                     plotly_js=f"../{PLOTLY_JS}"))]
    if spec.animation:
        jobs.append((f"figures/{spec.run_id}_animation.gif",
                     lambda path: write_animation(ds, path, **REPORT_ANIMATION)))
    for rel, write in jobs:
        try:
            write(out / rel)
            written.append(rel)
        except Exception as exc:  # a broken view must not lose the run
            problems.append(f"{rel}: {type(exc).__name__}: {exc}")
    return written, problems


def share_plotly_js(out: Path) -> str:
    """Write the plotly.js that the run viewers of ``out`` load; returns its name there."""
    from quadpayload.viz.viewer import PLOTLY_JS, write_plotly_js

    write_plotly_js(out)
    return PLOTLY_JS


def run_task(spec: RunSpec, scenario, out_dir: str, formats: Sequence[str]) -> dict[str, Any]:
    """Simulate one run, save ``result.nc`` + ``metrics.json``, draw its figures, write its
    viewer (:func:`_views`). The kernels are compiled (or loaded) on a few steps first, so the
    record holds the compile time and the run time apart."""
    from quadpayload.sim.simulation import simulate

    out = Path(out_dir)
    t0 = time.perf_counter()
    record: dict[str, Any] = {"run_id": spec.run_id, "figures": [], "problems": []}
    try:
        compile_s = warm_up(scenario)
        result = simulate(scenario)
        ds = result.to_dataset()
        # a viewer of an earlier run must not stand beside this run's result
        (out / spec.run_id / VIEWER).unlink(missing_ok=True)
        result.save(out / spec.run_id)
        metrics = json.loads((out / spec.run_id / "metrics.json").read_text())
        record.update(status=ds.attrs["status"], message=ds.attrs["status_message"],
                      status_time_s=float(ds.attrs["status_time_s"]),
                      t_end_s=float(ds["time"].values[-1]) if ds.sizes["time"] else 0.0,
                      wall_time_s=compile_s + float(result.wall_time_s),
                      compile_time_s=compile_s, run_time_s=float(result.wall_time_s),
                      metrics=metrics,
                      extras=extras(ds))
    except Exception as exc:
        record.update(status="error", message=f"{type(exc).__name__}: {exc}", metrics={},
                      extras={})
        return record
    t1 = time.perf_counter()
    record["figures"], record["problems"] = _draw(ds, out / "figures", spec.run_id,
                                                  spec.figures, formats)
    t2 = time.perf_counter()
    record["views"], problems = _views(ds, out, spec)
    record["problems"] += problems
    record["timing_s"] = {"simulate_save": t1 - t0, "figures": t2 - t1,
                          "views": time.perf_counter() - t2, "pid": os.getpid(),
                          "end": time.time()}
    return record


def _load_variables(path: Path, names: Sequence[str]):
    """Only ``names`` (those present) of a result file, with its attributes, in memory."""
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds[[n for n in names if n in ds]].load()


def compare_task(group: str, runs: list[tuple[str, str]], name: str, out_dir: str,
                 formats: Sequence[str], title: str = "") -> dict[str, Any]:
    """One comparison figure of a group: ``runs`` = [(run id, legend label)], ``title`` the
    figure's (default: the group)."""
    from quadpayload.viz.compare import comparison_figure, comparison_names, comparison_variables
    from quadpayload.viz.style import save_figure

    out = Path(out_dir)
    t0 = time.perf_counter()
    try:
        variables = comparison_variables(name)
        datasets = {f"{label} ({rid})": _load_variables(out / rid / "result.nc", variables)
                    for rid, label in runs}
        if name not in comparison_names(datasets):
            return {"group": group, "figures": [], "problems": []}
        fig = comparison_figure(datasets, name, title=title or group)
        paths = save_figure(fig, out / "figures" / f"compare-{group}_{name}", formats)
        fig.clear()
        return {"group": group, "figures": [f"figures/{p.name}" for p in paths], "problems": [],
                "timing_s": {"figure": time.perf_counter() - t0, "pid": os.getpid(),
                             "end": time.time()}}
    except Exception as exc:
        return {"group": group, "figures": [],
                "problems": [f"compare-{group}_{name}: {type(exc).__name__}: {exc}"]}


def warm_up(scenario) -> float:
    """Compile (or load from the cache) the kernels on a few steps of ``scenario``."""
    from quadpayload.sim.simulation import simulate

    start = time.perf_counter()
    tiny = scenario.model_copy(update={"sim": scenario.sim.model_copy(
        update={"t_final": 10 * scenario.sim.dt, "log_interval": scenario.sim.dt})})
    simulate(tiny)
    return time.perf_counter() - start
