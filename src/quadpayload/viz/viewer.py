"""An interactive 3D viewer of one run (``quadpayload view``): one self-contained HTML page
(plotly, with plotly.js inline, so it opens with no network) holding the 3D scene in the frame
that follows the leader — the ground, the design formation, the quads with their paths, the
desired positions, the payload and the cables coloured by tension (dashed while slack) — a
time slider with a play button, and, linked to the slider, the position errors, the thrusts
and (on the cable plant) the cable tensions over time with a cursor at the shown instant (a
click on them shows the clicked instant).

The slider's instants are dense where the scene changes fast and sparse where it rests
(:func:`quadpayload.viz.scene.adaptive_frame_indices`): the transient and the slack of the
cables play frame by frame at up to 20 frames per simulated second, the steady state in
steps of seconds. The page stays small and quick: the paths and the time series are reduced
for drawing (``viz.style.stride`` / ``viz.style.decimate``), what stays put in the leader's
frame (the ground, the design) is drawn once instead of in every frame, and the figure is
built as plain dictionaries and serialised without plotly's per-property validation, which
would cost seconds for a few hundred frames."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadpayload.sim.store import atomic_write_text
from quadpayload.viz.animate import CONTROLLER_NAMES, tension_colormap, tension_limit
from quadpayload.viz.scene import Scene, adaptive_frame_indices, run_scene, view_box
from quadpayload.viz.style import (
    DESIGN_COLOR,
    GROUND_COLOR,
    PAYLOAD_COLOR,
    QUAD_COLORS,
    decimate,
    stride,
)

MAX_FRAMES = 300       # slider positions
PATH_POINTS = 600      # per quad path in the 3D scene (besides every frame's sample)
SERIES_POINTS = 800    # per time series
CURSOR_COLOR = DESIGN_COLOR
DIV_ID = "quadpayload-view"


def _hex(rgba) -> str:
    r, g, b = (int(round(255 * c)) for c in rgba[:3])
    return f"#{r:02x}{g:02x}{b:02x}"


def _list(a: np.ndarray) -> list:
    """Floats rounded to the millimetre (NaN as None, which plotly leaves out)."""
    a = np.round(np.asarray(a, dtype=float), 4)
    return [None if not np.isfinite(v) else float(v) for v in a.ravel()]


def _colorscale(cmap, n: int = 11) -> list:
    return [[k / (n - 1), _hex(cmap(k / (n - 1)))] for k in range(n)]


class _Traces:
    """The figure's traces in order; a moving one keeps its index and the function that gives
    its data at a sample, for the frames."""

    def __init__(self, first: int):
        self.first = first
        self.data: list[dict] = []
        self.moving: list[tuple[int, object]] = []

    def add(self, trace: dict, at=None) -> int:
        """Add ``trace``; ``at(i)`` (when given) is its changing part at sample ``i``."""
        if at is not None:
            trace = {**trace, **at(self.first)}
            self.moving.append((len(self.data), at))
        self.data.append(trace)
        return len(self.data) - 1

    def frame(self, name: str, i: int) -> dict:
        return {"name": name, "data": [at(i) for _, at in self.moving],
                "traces": [k for k, _ in self.moving]}


def _xyz(points: np.ndarray) -> dict:
    """(..., 3) points as a trace's x, y, z."""
    p = np.asarray(points).reshape(-1, 3)
    return {"x": _list(p[:, 0]), "y": _list(p[:, 1]), "z": _list(p[:, 2])}


def _still(values: np.ndarray | None, idx: np.ndarray) -> bool:
    """Whether ``values`` (T, ...) stay the same (to 0.1 mm) at every frame."""
    if values is None:
        return True
    shown = values[idx]
    return bool(np.all(np.abs(shown - shown[:1]) < 1e-4) or not np.isfinite(shown).any())


def _design(s: Scene, i: int) -> np.ndarray:
    """The design formation at sample ``i`` as one line (NaN between pieces): the polygon of
    the desired positions and, on the cable plant, the desired cables down to the payload's
    desired position."""
    ring = np.vstack([s.desired[i], s.desired[i][:1]])
    if s.payload is None or s.payload_d is None:
        return ring
    gap = np.full((1, 3), np.nan)
    legs = [np.vstack([gap, s.desired[i][k:k + 1], s.payload_d[i][None]]) for k in range(s.n)]
    return np.vstack([ring, *legs])


def _ground(s: Scene, lo: np.ndarray, hi: np.ndarray) -> dict:
    """The ground (world z = 0) as a rectangle under the scene's box, at the first sample."""
    return {"x": _list([lo[0], hi[0], hi[0], lo[0]]), "y": _list([lo[1], lo[1], hi[1], hi[1]]),
            "z": _list([s.ground[0]] * 4)}


def _cable(s: Scene, i: int, k: int, top: float, cmap) -> dict:
    """Cable ``k`` at sample ``i``: quad to payload, coloured by tension, dashed while slack."""
    tension = float(s.tension[i, k])
    colour = _hex(cmap(min(max(tension / top, 0.0), 1.0))) if np.isfinite(tension) \
        else "#999999"
    note = f"cable {k + 1}: {tension:.2f} N" + (" (slack)" if s.slack[i, k] else "")
    return {**_xyz(np.stack([s.quads[i, k], s.cable_end(i, k)])), "hovertext": note,
            "line": {"color": colour, "width": 5,
                     "dash": "dash" if s.slack[i, k] else "solid"}}


def _axis(row: int) -> str:
    """The id of panel ``row``'s x axis ("x", "x2", ...; its y axis is the same with y)."""
    return "x" if row == 1 else f"x{row}"


@dataclass(frozen=True)
class _Panel:
    """A time-series panel beside the scene: ``values`` (T, N), one line per quad; ``span``
    its y range (None: the data's)."""

    values: np.ndarray
    heading: str
    label: str
    hover: str
    span: tuple[float, float] | None = None


def _panels(s: Scene, top: float | None) -> list[_Panel]:
    """The position errors and thrusts, and on a plant with cables the tensions, scaled to the
    cables' colour scale (``top``, N): a snap at a slack cable's end would flatten the rest of
    the run to a line, so a peak above the scale is stated in the heading instead."""
    panels = [_Panel(s.error, "position error per quad", "|e| [m]", "|position error| [m]"),
              _Panel(s.u[:, :, 0], "thrust u1 per quad", "u1 [N]", "u1 thrust [N]")]
    if s.tension is not None:
        heading, span = "cable tension per quad", (0.0, 1.15 * top)
        finite = np.where(np.isfinite(s.tension), s.tension, -np.inf)
        peak = np.unravel_index(np.argmax(finite), finite.shape)
        if finite[peak] > span[1]:
            heading += (f" (peak {finite[peak]:.1f} N at {s.time[peak[0]]:.2f} s, above the "
                        f"scale)")
        panels.append(_Panel(s.tension, heading, "T [N]", "cable tension [N]", span))
    return panels


def view_figure(ds, *, max_frames: int = MAX_FRAMES) -> dict:
    """The viewer of the run ``ds`` as a plotly figure dictionary (data, layout, frames)."""
    s = run_scene(ds)
    if s.time.size == 0:
        raise ValueError("the run logged no sample")
    idx = adaptive_frame_indices(s, max_frames)
    colors = [QUAD_COLORS[k % len(QUAD_COLORS)] for k in range(s.n)]
    traces = _Traces(int(idx[0]))
    lo, hi = view_box([s.quads, s.desired, s.payload])
    cables = s.payload is not None and s.tension is not None

    # the ground and the design formation: still when they stay put in the leader's frame
    traces.add({"type": "mesh3d", "name": "ground", "i": [0, 0], "j": [1, 2], "k": [2, 3],
                "color": GROUND_COLOR, "opacity": 0.35, "flatshading": True,
                "hoverinfo": "skip", "showlegend": True, "scene": "scene",
                **_ground(s, lo, hi)},
               at=None if _still(s.ground, idx) else lambda i: {"z": _list([s.ground[i]] * 4)})
    design_still = _still(s.desired, idx) and (s.payload is None or _still(s.payload_d, idx))
    traces.add({"type": "scatter3d", "mode": "lines", "name": "design polygon",
                "line": {"color": DESIGN_COLOR, "width": 2, "dash": "dot"},
                "hoverinfo": "skip", "scene": "scene", **_xyz(_design(s, int(idx[0])))},
               at=None if design_still else lambda i: _xyz(_design(s, i)))

    # the paths: a plain stride (which keeps them smooth) and every frame's sample
    path_idx = np.union1d(stride(s.time, PATH_POINTS), idx)
    for k in range(s.n):
        traces.add({"type": "scatter3d", "mode": "lines", "name": f"quad {k + 1} path",
                    **_xyz(s.quads[path_idx, k]), "legendgroup": f"q{k}",
                    "line": {"color": colors[k], "width": 2}, "opacity": 0.45,
                    "hoverinfo": "skip", "showlegend": False, "scene": "scene"})
    # the time series, linked to the slider by their cursors
    top = tension_limit(s, idx) if cables else None
    cmap = tension_colormap() if cables else None
    panels = _panels(s, top)
    for row, panel in enumerate(panels, start=1):
        t_red, v_red = decimate(s.time, panel.values, SERIES_POINTS)
        for k in range(s.n):
            traces.add({"type": "scattergl", "mode": "lines", "name": f"quad {k + 1}",
                        "x": _list(t_red[:, k]), "y": _list(v_red[:, k]),
                        "legendgroup": f"q{k}", "showlegend": row == 1,
                        "line": {"color": colors[k], "width": 1.2},
                        "xaxis": _axis(row), "yaxis": "y" + _axis(row)[1:],
                        "hovertemplate": f"quad {k + 1}: %{{y:.3f}} at %{{x:.2f}} s"
                                         f"<extra>{panel.hover}</extra>"})
    if cables and s.static_tension:
        traces.add({"type": "scatter", "mode": "lines", "name": "hover tension",
                    "x": [float(s.time[0]), float(s.time[-1])],
                    "y": [s.static_tension] * 2, "xaxis": _axis(len(panels)),
                    "yaxis": "y" + _axis(len(panels))[1:], "hoverinfo": "skip",
                    "line": {"color": DESIGN_COLOR, "width": 1, "dash": "dash"}})

    # the moving scene
    traces.add({"type": "scatter3d", "mode": "markers", "name": "quads",
                "marker": {"size": 6, "color": colors},
                "text": [f"quad {k + 1}" for k in range(s.n)],
                "hovertemplate": "%{text}<extra></extra>", "scene": "scene"},
               at=lambda i: _xyz(s.quads[i]))
    desired = {"type": "scatter3d", "mode": "markers", "name": "desired",
               "marker": {"size": 5, "color": "rgba(0,0,0,0)", "symbol": "circle-open",
                          "line": {"color": colors, "width": 2}},
               "hoverinfo": "skip", "scene": "scene"}
    if design_still:
        traces.add({**desired, **_xyz(s.desired[int(idx[0])])})
    else:
        traces.add(desired, at=lambda i: _xyz(s.desired[i]))
    if s.payload is not None:
        traces.add({"type": "scatter3d", "mode": "markers", "name": "payload",
                    "marker": {"size": 6, "symbol": "square", "color": PAYLOAD_COLOR},
                    "scene": "scene"}, at=lambda i: _xyz(s.payload[i]))
        desired_payload = {"type": "scatter3d", "mode": "markers", "name": "payload desired",
                           "marker": {"size": 5, "symbol": "square-open",
                                      "color": PAYLOAD_COLOR},
                           "hoverinfo": "skip", "scene": "scene"}
        if design_still:
            traces.add({**desired_payload, **_xyz(s.payload_d[int(idx[0])])})
        else:
            traces.add(desired_payload, at=lambda i: _xyz(s.payload_d[i]))
    for k in range(s.n if cables else 0):
        traces.add({"type": "scatter3d", "mode": "lines", "name": "cables",
                    "showlegend": k == 0, "legendgroup": "cables", "hoverinfo": "text",
                    "scene": "scene"}, at=lambda i, k=k: _cable(s, i, k, top, cmap))
    if cables:   # the colour scale of the cables, on a trace of no point
        traces.add({"type": "scatter3d", "mode": "markers", "x": [None], "y": [None],
                    "z": [None], "showlegend": False, "hoverinfo": "skip", "scene": "scene",
                    "marker": {"color": [0.0], "cmin": 0.0, "cmax": top,
                               "colorscale": _colorscale(cmap), "showscale": True,
                               "colorbar": {"title": {"text": "cable<br>tension [N]<br>"
                                                              "(dashed:<br>slack)"},
                                            "x": 0.575, "y": 0.55, "len": 0.6,
                                            "thickness": 12}}})
    for row, panel in enumerate(panels, start=1):
        finite = panel.values[np.isfinite(panel.values)]
        span = list(panel.span) if panel.span else \
            [float(finite.min()), float(finite.max())] if finite.size else [0.0, 1.0]
        traces.add({"type": "scatter", "mode": "lines", "name": "now", "y": span,
                    "line": {"color": CURSOR_COLOR, "width": 1, "dash": "dot"},
                    "hoverinfo": "skip", "showlegend": False,
                    "xaxis": _axis(row), "yaxis": "y" + _axis(row)[1:]},
                   at=lambda i: {"x": [round(float(s.time[i]), 4)] * 2})

    names = frame_names(s.time[idx])
    frames = [traces.frame(name, int(i)) for name, i in zip(names, idx, strict=True)]
    return {"data": traces.data, "layout": _layout(s, frames, lo, hi, panels),
            "frames": frames}


def frame_names(times: np.ndarray) -> list[str]:
    """The frames' names, which are the slider's labels: the times with the fewest decimals
    (two at least) that tell every frame apart."""
    for digits in range(2, 7):
        names = [f"{t:.{digits}f}" for t in times]
        if len(set(names)) == len(names):
            return names
    return names


def _layout(s: Scene, frames: list[dict], lo: np.ndarray, hi: np.ndarray,
            panels: list[_Panel]) -> dict:
    controller = CONTROLLER_NAMES.get(s.controller, s.controller)
    axis = {"showbackground": True, "backgroundcolor": "#f4f6f8", "gridcolor": "#d0d4d9"}
    step_args = {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                 "transition": {"duration": 0}}
    steps = [{"label": f["name"], "method": "animate", "args": [[f["name"]], step_args]}
             for f in frames]
    title = (f"{s.name}: {controller} on the {s.plant} plant, in the frame that follows the "
             f"leader (origin: the leader's desired position)")
    # the panels share the right column, top to bottom, and one time axis
    rows, top, bottom, gap = len(panels), 0.97, 0.15, 0.08
    height = (top - bottom - gap * (rows - 1)) / rows
    series = {}
    annotations = []
    for row, panel in enumerate(panels, start=1):
        upper = top - (row - 1) * (height + gap)
        last = row == rows
        x, y = _axis(row), "y" + _axis(row)[1:]
        series[f"xaxis{x[1:]}"] = {"domain": [0.7, 1.0], "anchor": y,
                                   **({} if row == 1 else {"matches": "x"}),
                                   **({"title": {"text": "time [s]"}} if last
                                      else {"showticklabels": False})}
        series[f"yaxis{x[1:]}"] = {"domain": [upper - height, upper], "anchor": x,
                                   "title": {"text": panel.label},
                                   **({"range": list(panel.span)} if panel.span else {})}
        annotations.append({"text": panel.heading, "showarrow": False, "x": 0.7, "y": upper + 0.005,
                            "xref": "paper", "yref": "paper", "xanchor": "left",
                            "yanchor": "bottom"})
    return {
        "title": {"text": title, "x": 0.01, "font": {"size": 15}},
        "height": 720 if rows < 3 else 800, "margin": {"l": 10, "r": 20, "t": 60, "b": 10},
        "legend": {"orientation": "h", "x": 0.0, "y": 1.0, "yanchor": "bottom",
                   "font": {"size": 11}},
        "scene": {"domain": {"x": [0.0, 0.56], "y": [0.06, 1.0]}, "aspectmode": "data",
                  "xaxis": {**axis, "title": {"text": "x [m]"}, "range": [lo[0], hi[0]]},
                  "yaxis": {**axis, "title": {"text": "y [m]"}, "range": [lo[1], hi[1]]},
                  "zaxis": {**axis, "title": {"text": "z [m]"}, "range": [lo[2], hi[2]]},
                  "camera": {"eye": {"x": 1.5, "y": -1.7, "z": 0.9}}},
        **series,
        "annotations": annotations,
        "updatemenus": [{
            "type": "buttons", "direction": "left", "x": 0.0, "y": 0.0, "xanchor": "left",
            "yanchor": "top", "pad": {"t": 30, "r": 10}, "showactive": False,
            "buttons": [
                {"label": "▶ play", "method": "animate",
                 "args": [None, {"mode": "immediate", "fromcurrent": True,
                                 "frame": {"duration": 80, "redraw": True},
                                 "transition": {"duration": 0}}]},
                {"label": "❚❚ pause", "method": "animate",
                 "args": [[None], {"mode": "immediate", "frame": {"duration": 0,
                                                                  "redraw": False},
                                   "transition": {"duration": 0}}]}]}],
        "sliders": [{"active": 0, "x": 0.12, "y": 0.0, "len": 0.86, "xanchor": "left",
                     "yanchor": "top", "pad": {"t": 20},
                     "currentvalue": {"prefix": "t = ", "suffix": " s",
                                      "font": {"color": "#222222", "size": 13}},
                     # a label per step would overlap: the current value says the time
                     "font": {"color": "rgba(0,0,0,0)"}, "ticklen": 3, "minorticklen": 0,
                     "steps": steps}],
    }


# a click on a time series shows that instant: the frame nearest to the clicked time
SEEK_SCRIPT = """
var gd = document.getElementById('{plot_id}');
var times = gd.layout.sliders[0].steps.map(function (s) { return parseFloat(s.label); });
gd.on('plotly_click', function (ev) {
  var p = ev.points && ev.points[0];
  if (!p || p.data.type === 'scatter3d') { return; }
  var best = 0;
  for (var k = 1; k < times.length; k++) {
    if (Math.abs(times[k] - p.x) < Math.abs(times[best] - p.x)) { best = k; }
  }
  Plotly.animate(gd, [gd.layout.sliders[0].steps[best].label],
                 {mode: 'immediate', frame: {duration: 0, redraw: true},
                  transition: {duration: 0}});
});
"""


PLOTLY_JS = "plotly.min.js"


def view_html(ds, *, max_frames: int = MAX_FRAMES, plotly_js: str | None = None) -> str:
    """The viewer of ``ds`` as one HTML page: self-contained (plotly.js inline) by default, or
    loading plotly.js from the relative URL ``plotly_js`` (viewers that share one copy, written
    by :func:`write_plotly_js`)."""
    import plotly.io as pio

    fig = view_figure(ds, max_frames=max_frames)
    return pio.to_html(fig, include_plotlyjs=True if plotly_js is None else plotly_js,
                       full_html=True, validate=False, div_id=DIV_ID, auto_play=False,
                       post_script=SEEK_SCRIPT,
                       config={"responsive": True, "displaylogo": False})


def write_view(ds, path: str | Path, *, max_frames: int = MAX_FRAMES,
               plotly_js: str | None = None) -> Path:
    """Write :func:`view_html` of ``ds`` to ``path`` (through a temporary file)."""
    return atomic_write_text(path, view_html(ds, max_frames=max_frames, plotly_js=plotly_js))


def write_plotly_js(folder: str | Path) -> Path:
    """Write the plotly.js of the installed plotly into ``folder`` as :data:`PLOTLY_JS`, for
    viewers that load it from there; returns its path."""
    from plotly.offline import get_plotlyjs

    return atomic_write_text(Path(folder) / PLOTLY_JS, get_plotlyjs())
