"""An interactive 3D viewer of one run (``quadpayload view``): one self-contained HTML page
(plotly, with plotly.js inline, so it opens with no network) holding the 3D scene in the frame
that follows the leader — the quads with their paths, the desired positions, the payload and
the cables coloured by tension (dashed while slack) — a time slider with a play button, and,
linked to the slider, the position errors and the thrusts over time with a cursor at the shown
instant (a click on them shows the clicked instant).

The page stays small and quick: the paths and the time series are reduced for drawing
(``viz.style.stride`` / ``viz.style.decimate``) and the slider has at most ``MAX_FRAMES``
instants. The figure is built as plain dictionaries and serialised without plotly's
per-property validation, which would cost seconds for a few hundred frames.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from quadpayload.sim.store import atomic_write_text
from quadpayload.viz.animate import CONTROLLER_NAMES, tension_colormap, tension_limit
from quadpayload.viz.scene import Scene, frame_indices, run_scene, view_box
from quadpayload.viz.style import QUAD_COLORS, decimate, stride

MAX_FRAMES = 240       # slider positions
PATH_POINTS = 600      # per quad path in the 3D scene
SERIES_POINTS = 800    # per time series
PAYLOAD_COLOR = "#333333"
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
    """The figure's traces in order; the moving ones remember their index for the frames."""

    def __init__(self):
        self.data: list[dict] = []

    def add(self, trace: dict) -> int:
        self.data.append(trace)
        return len(self.data) - 1


def _moving(scene: Scene, i: int, norm_top: float | None, cmap) -> list[dict]:
    """The moving traces at sample ``i``: quads, desired positions, payload and its desired
    position, one trace per cable, the time cursors of the two panels."""
    s = scene
    out = [{"x": _list(s.quads[i, :, 0]), "y": _list(s.quads[i, :, 1]),
            "z": _list(s.quads[i, :, 2])},
           {"x": _list(s.desired[i, :, 0]), "y": _list(s.desired[i, :, 1]),
            "z": _list(s.desired[i, :, 2])}]
    if s.payload is not None:
        out.append({"x": _list(s.payload[i, :1]), "y": _list(s.payload[i, 1:2]),
                    "z": _list(s.payload[i, 2:])})
        out.append({"x": _list(s.payload_d[i, :1]), "y": _list(s.payload_d[i, 1:2]),
                    "z": _list(s.payload_d[i, 2:])})
        if s.tension is not None:
            for k in range(s.n):
                tension = float(s.tension[i, k])
                ends = np.stack([s.quads[i, k], s.payload[i]])
                colour = _hex(cmap(min(max(tension / norm_top, 0.0), 1.0))) \
                    if np.isfinite(tension) else "#999999"
                note = f"cable {k + 1}: {tension:.2f} N" + (" (slack)" if s.slack[i, k] else "")
                out.append({"x": _list(ends[:, 0]), "y": _list(ends[:, 1]),
                            "z": _list(ends[:, 2]), "hovertext": [note, note],
                            "line": {"color": colour, "width": 5,
                                     "dash": "dash" if s.slack[i, k] else "solid"}})
    t = float(s.time[i])
    out += [{"x": [t, t]}, {"x": [t, t]}]
    return out


def view_figure(ds, *, max_frames: int = MAX_FRAMES) -> dict:
    """The viewer of the run ``ds`` as a plotly figure dictionary (data, layout, frames)."""
    s = run_scene(ds)
    if s.time.size == 0:
        raise ValueError("the run logged no sample")
    duration = float(s.time[-1] - s.time[0])
    step = max(duration / max(max_frames - 1, 1), float(np.median(np.diff(s.time)))
               if s.time.size > 1 else 1.0)
    idx = frame_indices(s.time, step=step)
    colors = [QUAD_COLORS[k % len(QUAD_COLORS)] for k in range(s.n)]
    traces = _Traces()
    lo, hi = view_box([s.quads, s.desired, s.payload])

    # static: the paths (reduced by a plain stride, which keeps them smooth)
    path_idx = stride(s.time, PATH_POINTS)
    for k in range(s.n):
        traces.add({"type": "scatter3d", "mode": "lines", "name": f"quad {k + 1} path",
                    "x": _list(s.quads[path_idx, k, 0]), "y": _list(s.quads[path_idx, k, 1]),
                    "z": _list(s.quads[path_idx, k, 2]), "legendgroup": f"q{k}",
                    "line": {"color": colors[k], "width": 2}, "opacity": 0.45,
                    "hoverinfo": "skip", "showlegend": False, "scene": "scene"})
    # the time series, linked to the slider by their cursors
    for row, (values, label) in enumerate(((s.error, "|position error| [m]"),
                                           (s.u[:, :, 0], "u1 thrust [N]")), start=1):
        t_red, v_red = decimate(s.time, values, SERIES_POINTS)
        for k in range(s.n):
            traces.add({"type": "scattergl", "mode": "lines", "name": f"quad {k + 1}",
                        "x": _list(t_red[:, k]), "y": _list(v_red[:, k]),
                        "legendgroup": f"q{k}", "showlegend": row == 1,
                        "line": {"color": colors[k], "width": 1.2},
                        "xaxis": "x" if row == 1 else "x2", "yaxis": "y" if row == 1 else "y2",
                        "hovertemplate": f"quad {k + 1}: %{{y:.3f}} at %{{x:.2f}} s"
                                         f"<extra>{label}</extra>"})
    # moving: their order is the order of _moving's entries
    top = tension_limit(s, idx) if s.tension is not None else None
    cmap = tension_colormap() if s.tension is not None else None
    first = _moving(s, int(idx[0]), top, cmap)
    moving = [traces.add({"type": "scatter3d", "mode": "markers", "name": "quads",
                          **first[0], "marker": {"size": 6, "color": colors},
                          "text": [f"quad {k + 1}" for k in range(s.n)],
                          "hovertemplate": "%{text}<extra></extra>", "scene": "scene"}),
              traces.add({"type": "scatter3d", "mode": "markers", "name": "desired",
                          **first[1], "marker": {"size": 5, "color": "rgba(0,0,0,0)",
                                                 "line": {"color": colors, "width": 2},
                                                 "symbol": "circle-open"},
                          "hoverinfo": "skip", "scene": "scene"})]
    if s.payload is not None:
        moving += [traces.add({"type": "scatter3d", "mode": "markers", "name": "payload",
                               **first[2], "marker": {"size": 6, "symbol": "square",
                                                      "color": PAYLOAD_COLOR},
                               "scene": "scene"}),
                   traces.add({"type": "scatter3d", "mode": "markers",
                               "name": "payload desired", **first[3],
                               "marker": {"size": 5, "symbol": "square-open",
                                          "color": PAYLOAD_COLOR}, "hoverinfo": "skip",
                               "scene": "scene"})]
        for k, cable in enumerate(first[4:4 + (s.n if s.tension is not None else 0)]):
            moving.append(traces.add({"type": "scatter3d", "mode": "lines", **cable,
                                      "name": "cables",
                                      "showlegend": k == 0, "legendgroup": "cables",
                                      "hoverinfo": "text", "scene": "scene"}))
        if s.tension is not None:   # the colour scale of the cables, on a trace of no point
            traces.add({"type": "scatter3d", "mode": "markers", "x": [None], "y": [None],
                        "z": [None], "showlegend": False, "hoverinfo": "skip",
                        "scene": "scene",
                        "marker": {"color": [0.0], "cmin": 0.0, "cmax": top,
                                   "colorscale": _colorscale(cmap), "showscale": True,
                                   "colorbar": {"title": {"text": "cable<br>tension [N]<br>"
                                                                  "(dashed:<br>slack)"},
                                                "x": 0.575, "y": 0.55, "len": 0.6,
                                                "thickness": 12}}})
    for row, values in ((1, s.error), (2, s.u[:, :, 0])):
        finite = values[np.isfinite(values)]
        span = [float(finite.min()), float(finite.max())] if finite.size else [0.0, 1.0]
        moving.append(traces.add({"type": "scatter", "mode": "lines", "name": "now",
                                  **first[row - 3], "y": span,
                                  "line": {"color": "#555555", "width": 1, "dash": "dot"},
                                  "hoverinfo": "skip", "showlegend": False,
                                  "xaxis": "x" if row == 1 else "x2",
                                  "yaxis": "y" if row == 1 else "y2"}))

    # frame names are the slider's labels: enough decimals to tell every frame apart
    digits = max(2, int(np.ceil(-np.log10(step))) + 1) if step < 0.01 else 2
    frames = [{"name": f"{s.time[i]:.{digits}f}", "data": _moving(s, int(i), top, cmap),
               "traces": moving} for i in idx]
    return {"data": traces.data, "layout": _layout(s, frames, lo, hi), "frames": frames}


def _layout(s: Scene, frames: list[dict], lo: np.ndarray, hi: np.ndarray) -> dict:
    controller = CONTROLLER_NAMES.get(s.controller, s.controller)
    axis = {"showbackground": True, "backgroundcolor": "#f4f6f8", "gridcolor": "#d0d4d9"}
    step_args = {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                 "transition": {"duration": 0}}
    steps = [{"label": f["name"], "method": "animate", "args": [[f["name"]], step_args]}
             for f in frames]
    title = (f"{s.name}: {controller} on the {s.plant} plant, in the frame that follows the "
             f"leader (origin: the leader's desired position)")
    return {
        "title": {"text": title, "x": 0.01, "font": {"size": 15}},
        "height": 720, "margin": {"l": 10, "r": 20, "t": 60, "b": 10},
        "legend": {"orientation": "h", "x": 0.0, "y": 1.0, "yanchor": "bottom",
                   "font": {"size": 11}},
        "scene": {"domain": {"x": [0.0, 0.56], "y": [0.06, 1.0]}, "aspectmode": "data",
                  "xaxis": {**axis, "title": {"text": "x [m]"}, "range": [lo[0], hi[0]]},
                  "yaxis": {**axis, "title": {"text": "y [m]"}, "range": [lo[1], hi[1]]},
                  "zaxis": {**axis, "title": {"text": "z [m]"}, "range": [lo[2], hi[2]]},
                  "camera": {"eye": {"x": 1.5, "y": -1.7, "z": 0.9}}},
        "xaxis": {"domain": [0.7, 1.0], "anchor": "y", "matches": "x2",
                  "showticklabels": False},
        "yaxis": {"domain": [0.6, 0.97], "anchor": "x", "title": {"text": "|e| [m]"}},
        "xaxis2": {"domain": [0.7, 1.0], "anchor": "y2", "title": {"text": "time [s]"}},
        "yaxis2": {"domain": [0.15, 0.52], "anchor": "x2", "title": {"text": "u1 [N]"}},
        "annotations": [
            {"text": "position error per quad", "showarrow": False, "x": 0.7, "y": 1.0,
             "xref": "paper", "yref": "paper", "xanchor": "left", "yanchor": "bottom"},
            {"text": "thrust u1 per quad", "showarrow": False, "x": 0.7, "y": 0.55,
             "xref": "paper", "yref": "paper", "xanchor": "left", "yanchor": "bottom"}],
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
