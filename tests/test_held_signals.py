"""Zero-order-hold inputs are drawn as what they are: under sampled control a held value stays
until the next control instant, so the drawn line is a staircase (every segment horizontal or
vertical), in a run's inputs figure and in the overlays, and never a ramp between samples."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_runs import synthetic_run

from quadpayload.viz import compare, run_figures, timeaxes


def _segments_in(ax, start: float, end: float) -> list[np.ndarray]:
    """The drawn vertices (after the draw style) of every line of ``ax`` that varies inside
    [start, end], cut to that window."""
    out = []
    for line in ax.lines:
        v = np.asarray(line.get_path().vertices, dtype=float)
        v = v[(v[:, 0] >= start) & (v[:, 0] <= end)]
        if len(v) > 2 and np.ptp(v[:, 1]) > 0.0:
            out.append(v)
    return out


def _is_staircase(v: np.ndarray) -> bool:
    d = np.diff(v, axis=0)
    return bool(np.all((d[:, 0] == 0.0) | (d[:, 1] == 0.0)))


@pytest.fixture(scope="module")
def sampled():
    return synthetic_run("sampled", sampled=True)


def _switching_column(fig, ds, rows: int):
    windows = timeaxes.time_windows(ds, switching=True)
    assert windows[-1].kind == "switching"
    grid = np.array(fig.get_axes()).reshape(rows, len(windows))
    return grid[:, -1], windows[-1]


def test_the_inputs_of_a_sampled_run_are_a_staircase_in_the_switching_window(sampled):
    fig = run_figures.inputs(sampled)
    column, w = _switching_column(fig, sampled, 4)
    lines = _segments_in(column[0], w.start, w.end)      # u1: the held square wave
    assert lines, "no varying u1 line in the switching window"
    for v in lines:
        assert _is_staircase(v)
        # one step per control period: the 0.2 s window at 100 Hz holds about 20 values
        assert len(v) >= 2 * 18


def test_a_column_too_dense_for_its_holds_is_drawn_as_their_envelope(sampled):
    # 3000 held samples in a column of 900 points: each hold is narrower than a pixel, so the
    # column draws the min/max envelope (the band a chattering input fills), not a staircase
    fig = run_figures.inputs(sampled)
    windows = timeaxes.time_windows(sampled, switching=True)
    grid = np.array(fig.get_axes()).reshape(4, len(windows))
    whole = grid[0, [w.kind for w in windows].index("whole")]
    assert all(line.get_drawstyle() == "default" for line in whole.lines)
    u1 = [line for line in whole.lines if np.ptp(line.get_ydata()) > 0]
    assert u1 and all(np.ptp(line.get_ydata()) == pytest.approx(100.0) for line in u1)


def test_the_overlay_of_sampled_runs_is_a_staircase(sampled):
    other = synthetic_run("other", controller="smc_unknown", sampled=True)
    fig = compare.comparison_figure({"a": sampled, "b": other}, "inputs")
    column, w = _switching_column(fig, sampled, 4)
    lines = _segments_in(column[0], w.start, w.end)
    assert len(lines) >= 2
    assert all(_is_staircase(v) for v in lines)


def test_continuous_inputs_are_not_drawn_as_steps():
    ds = synthetic_run("continuous", t_final=2.0)
    fig = run_figures.inputs(ds)
    assert all(line.get_drawstyle() == "default" for ax in fig.get_axes() for line in ax.lines)
