"""One palette per role: a colour means one quad, one controller or one network output in every
figure; and the figures are drawn to show their data: zooms around the steady value, the
weights on a log axis, the paths in the leader's frame."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_hex
from synthetic_runs import SIDE, synthetic_run

from quadpayload.viz import compare, run_figures, style, timeaxes
from quadpayload.viz.presentation import CONTROLLER_LOOKS


def _legend_colours(fig) -> dict[str, str]:
    out = {}
    for legend in fig.legends:
        for handle, text in zip(legend.legend_handles, legend.get_texts(), strict=True):
            out[text.get_text()] = to_hex(handle.get_color())
    return out


@pytest.fixture(scope="module")
def runs():
    return {kind: synthetic_run(kind, controller=kind, t_final=4.0)
            for kind in ("geometric", "pid", "nsmc", "smc_known")}


def test_a_controller_has_one_colour_in_every_comparison_and_it_is_no_quad_s(runs):
    first = compare.comparison_figure({k: runs[k] for k in ("geometric", "pid", "nsmc")},
                                      "position_error")
    second = compare.comparison_figure({k: runs[k] for k in ("smc_known", "nsmc", "pid",
                                                             "geometric")}, "inputs")
    a, b = _legend_colours(first), _legend_colours(second)
    quads = {to_hex(c) for c in style.QUAD_COLORS}
    for kind in ("geometric", "pid", "nsmc"):
        assert a[kind] == b[kind], kind                      # the same in both figures
        assert a[kind] == to_hex(style.controller_color(kind))
    colours = set(a.values()) | set(b.values())
    assert len({b[k] for k in b if k in runs}) == 4           # one colour per controller
    assert not colours & quads, "a controller drawn in a quad's colour"


def test_the_palettes_do_not_share_a_colour():
    quads = {to_hex(c) for c in style.QUAD_COLORS}
    controllers = {to_hex(c) for c in style.CONTROLLER_COLORS.values()}
    controllers |= {to_hex(look.color) for look in CONTROLLER_LOOKS.values() if look.color}
    spares = {to_hex(c) for c in style.EXTRA_COLORS}
    outputs = {to_hex(c) for c in style.OUTPUT_COLORS}
    assert len(controllers) == len(style.CONTROLLER_COLORS)    # distinct per controller
    for x, y in ((quads, controllers), (quads, spares), (quads, outputs),
                 (controllers, outputs), (controllers, spares)):
        assert not x & y


def test_the_weights_are_on_a_log_axis_in_the_outputs_palette(runs):
    fig = run_figures.weight_norms(runs["nsmc"])
    drawn = {to_hex(line.get_color()) for ax in fig.get_axes() for line in ax.lines
             if len(line.get_xdata()) > 2}
    assert all(ax.get_yscale() == "log" for ax in fig.get_axes())
    assert drawn == {to_hex(c) for c in style.OUTPUT_COLORS}
    # the six norms, 0.6 down to 6e-6, all lie above the floor: none is drawn on it
    assert fig.get_axes()[0].get_ylim()[0] < 6e-6


def test_a_zoom_centres_the_steady_value_and_leaves_zero_out():
    ds = synthetic_run("offset", t_final=60.0, log_interval=0.05)
    t = ds["time"].values
    err = ds["position_error"].values.copy()
    err[:, :, 0] = 0.9 + 5.0 * np.exp(-t / 2.0)[:, None]   # settles to a 0.9 m offset
    ds["position_error"] = (("time", "quad", "axis"), err)
    fig = run_figures.position_errors(ds)
    windows = timeaxes.time_windows(ds)
    grid = np.array(fig.get_axes()).reshape(3, len(windows))
    lo, hi = grid[0, [w.kind for w in windows].index("whole")].get_ylim()
    assert lo > 0.0, "the zoom reaches down to zero"
    assert 0.25 < (0.9 - lo) / (hi - lo) < 0.75


def test_the_paths_are_drawn_in_the_leader_s_frame(runs):
    ds = synthetic_run("travel", t_final=30.0, log_interval=0.05)   # the team flies 30 m in x
    ax = run_figures.trajectories_3d(ds).get_axes()[0]
    assert np.ptp(ax.get_xlim()) < SIDE + 1.0
    assert any(line.get_label() == "payload" for line in ax.lines)
