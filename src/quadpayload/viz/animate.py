"""An animation of one run in the frame that follows the leader (``quadpayload animate``):
a top view (x-y) and a side view (x-z) with the quads and their recent paths, the desired
positions and the design polygon, the payload and its desired position, and the cables coloured
by tension (dashed while slack); the time and the key numbers of the instant (smallest quad-quad
distance, largest tension, slack cables, largest position error) above the panels.

Frames are drawn with matplotlib on one Agg canvas: the axes once, then per frame only the
moving artists (blitting), which keeps a frame at a few milliseconds. MP4 goes through the
ffmpeg binary that the ``imageio-ffmpeg`` wheel ships (H.264), GIF through Pillow (one palette
for all frames). The file is written to a temporary name and renamed, so a killed run leaves
no half file.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quadpayload.sim.store import atomic_write
from quadpayload.viz.scene import Scene, frame_indices, min_quad_distance, run_scene, view_box
from quadpayload.viz.style import GROUND_COLOR, PAYLOAD_COLOR, QUAD_COLORS, STYLE, new_figure

FORMATS = (".mp4", ".gif")
TRAIL_S = 3.0           # seconds of path drawn behind each quad
SLACK_STYLE = (0, (3, 2))
FIGURE_SIZE = (9.6, 5.4)   # inches, 16:9
# larger text than a printed figure's: a frame is seen at its pixel size, not at 60 %
ANIMATION_STYLE = {"font.size": 10, "axes.labelsize": 9.5, "xtick.labelsize": 9,
                   "ytick.labelsize": 9}
CONTROLLER_NAMES = {"nsmc": "NSMC", "smc_known": "SMC known", "smc_unknown": "SMC unknown"}


@dataclass(frozen=True)
class Animation:
    """What :func:`write_animation` wrote: the file, its frame count and size in pixels, the
    frame rate and the simulated window it shows (s)."""

    path: Path
    frames: int
    width: int
    height: int
    fps: float
    start_s: float
    end_s: float


def tension_colormap():
    """viridis without its palest tenth (yellow is lost on white), for cable tensions."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap

    return ListedColormap(colormaps["viridis"](np.linspace(0.0, 0.88, 256)), name="tension")


def tension_limit(scene: Scene, idx: np.ndarray) -> float:
    """The top of the tension colour scale, N: twice the static tension or the 99th
    percentile of the shown tensions, whichever is larger."""
    shown = scene.tension[idx]
    shown = shown[np.isfinite(shown)]
    top = float(np.percentile(shown, 99)) if shown.size else 1.0
    return max(top, 2.0 * (scene.static_tension or 0.0), 1e-6)


class _Drawing:
    """The figure and its moving artists; :meth:`frame` draws sample ``i`` and returns it as an
    (H, W, 3) uint8 array."""

    def __init__(self, scene: Scene, idx: np.ndarray, width: int, height: int):
        import matplotlib
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import Normalize

        self.scene, s = scene, scene
        self.cables = s.payload is not None and s.tension is not None
        # one layout in inches at every size: the pixel width sets the dpi
        dpi = width / FIGURE_SIZE[0]
        with matplotlib.rc_context({**STYLE, **ANIMATION_STYLE}):
            fig = self.fig = new_figure(FIGURE_SIZE)
            fig.set_dpi(dpi)
            right = 0.86 if self.cables else 0.97
            top_ax = fig.add_axes((0.07, 0.12, 0.42, 0.7))
            side_ax = fig.add_axes((0.56, 0.12, right - 0.59, 0.7))
            # the box holds every drawn point: the shown samples and the paths behind them
            shown = slice(int(np.searchsorted(s.time, s.time[idx[0]] - TRAIL_S)),
                          int(idx[-1]) + 1)
            lo, hi = view_box([s.quads[shown], s.desired[shown],
                               None if s.payload is None else s.payload[shown]])
            for ax, (a, b), names in ((top_ax, (0, 1), ("x", "y")), (side_ax, (0, 2),
                                                                     ("x", "z"))):
                ax.set_xlim(lo[a], hi[a])
                ax.set_ylim(lo[b], hi[b])
                ax.set_aspect("equal", adjustable="box")
                ax.set_xlabel(f"{names[0]} − leader's desired {names[0]} [m]")
                ax.set_ylabel(f"{names[1]} − leader's desired {names[1]} [m]")
            top_ax.set_title("top view", fontsize=9.5, pad=3)
            side_ax.set_title("side view", fontsize=9.5, pad=3)
            controller = CONTROLLER_NAMES.get(s.controller, s.controller)
            fig.text(0.5, 0.975, f"{s.name}: {controller} on the {s.plant} plant, in the "
                                 f"frame that follows the leader", ha="center", va="top",
                     fontsize=12, fontweight="bold")
            self.numbers = fig.text(0.5, 0.92, "", ha="center", va="top", fontsize=10,
                                    family="monospace", animated=True)
            self.norm = self.cmap = None
            if self.cables:
                self.norm = Normalize(0.0, tension_limit(s, idx))
                self.cmap = tension_colormap()
                cax = fig.add_axes((0.9, 0.2, 0.015, 0.62))
                bar = fig.colorbar(ScalarMappable(self.norm, self.cmap), cax=cax)
                bar.set_label("cable tension [N]")
                note = "dashed: slack"
                if s.static_tension:
                    cax.axhline(s.static_tension, color="white", lw=1.5)
                    note = f"white: hover\n({s.static_tension:.2f} N)\n" + note
                fig.text(0.885, 0.17, note, ha="left", va="top", fontsize=8)
            self.panels = [self._artists(top_ax, (0, 1)), self._artists(side_ax, (0, 2))]
            self.ground = side_ax.axhline(0.0, color=GROUND_COLOR, lw=1.5, animated=True)
            self.moving = [self.numbers, self.ground] + [a for p in self.panels
                                                         for a in p["all"]]
            fig.canvas.draw()
            self.background = fig.canvas.copy_from_bbox(fig.bbox)

    def _artists(self, ax, dims: tuple[int, int]) -> dict:
        s, n = self.scene, self.scene.n
        colors = [QUAD_COLORS[k % len(QUAD_COLORS)] for k in range(n)]
        out = {"dims": dims, "ax": ax}
        out["polygon"], = ax.plot([], [], color="#999999", lw=0.8, ls=":", animated=True)
        out["trails"] = [ax.plot([], [], color=c, lw=0.9, alpha=0.6, animated=True)[0]
                         for c in colors]
        out["cables"] = [ax.plot([], [], lw=1.6, animated=True)[0]
                         for _ in range(n if self.cables else 0)]
        out["desired"] = ax.scatter(np.zeros(n), np.zeros(n), s=46, facecolors="none",
                                    edgecolors=colors, linewidths=1.0, animated=True,
                                    label="desired")
        out["quads"] = ax.scatter(np.zeros(n), np.zeros(n), s=30, c=colors, zorder=4,
                                  animated=True, label="quads")
        out["payload"] = out["payload_d"] = out["body"] = None
        if s.rigid:   # the rigid payload's outline through its attachment points
            out["body"], = ax.plot([], [], color=PAYLOAD_COLOR, lw=1.2, marker=".",
                                   animated=True)
        if s.payload is not None:
            out["payload_d"] = ax.scatter([0.0], [0.0], s=50, marker="s", facecolors="none",
                                          edgecolors=PAYLOAD_COLOR, animated=True)
            out["payload"] = ax.scatter([0.0], [0.0], s=36, marker="s", c=PAYLOAD_COLOR,
                                        zorder=4, animated=True)
        out["all"] = ([out["polygon"], *out["trails"], *out["cables"], out["desired"],
                       out["quads"]]
                      + [a for a in (out["payload_d"], out["payload"], out["body"]) if a])
        return out

    def _update(self, i: int) -> None:
        s = self.scene
        t0 = np.searchsorted(s.time, s.time[i] - TRAIL_S)
        for p in self.panels:
            a, b = p["dims"]
            ring = np.vstack([s.desired[i], s.desired[i][:1]])
            p["polygon"].set_data(ring[:, a], ring[:, b])
            for k, line in enumerate(p["trails"]):
                line.set_data(s.quads[t0:i + 1, k, a], s.quads[t0:i + 1, k, b])
            p["desired"].set_offsets(s.desired[i][:, (a, b)])
            p["quads"].set_offsets(s.quads[i][:, (a, b)])
            if p["payload"] is not None:
                p["payload"].set_offsets(s.payload[i][None, (a, b)])
                p["payload_d"].set_offsets(s.payload_d[i][None, (a, b)])
            if p["body"] is not None:
                ring = np.vstack([s.anchors[i], s.anchors[i][:1]])
                p["body"].set_data(ring[:, a], ring[:, b])
            for k, line in enumerate(p["cables"]):
                end = s.cable_end(i, k)
                line.set_data([s.quads[i, k, a], end[a]], [s.quads[i, k, b], end[b]])
                line.set_color(self.cmap(self.norm(s.tension[i, k])))
                line.set_linestyle(SLACK_STYLE if s.slack[i, k] else "-")
        self.ground.set_ydata([-s.origin[i, 2]] * 2)
        self.numbers.set_text(key_numbers(s, i))

    def frame(self, i: int) -> np.ndarray:
        canvas = self.fig.canvas
        self._update(i)
        canvas.restore_region(self.background)
        for artist in self.moving:
            self.fig.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def frame_figure(ds, at: float, *, width: int = 960):
    """The frame of the run ``ds`` nearest to time ``at`` (s) as a matplotlib figure, with
    the recent paths and the axes of a one-frame window (for a still, or to check a layout)."""
    scene = run_scene(ds)
    idx = frame_indices(scene.time, start=at, end=at, step=1.0)
    if idx.size == 0:
        raise ValueError(f"no logged sample at {at:g} s")
    drawing = _Drawing(scene, idx, width, int(round(width * 9 / 16)) // 2 * 2)
    drawing._update(int(idx[0]))
    for artist in drawing.moving:
        artist.set_animated(False)
    return drawing.fig


def key_numbers(scene: Scene, i: int) -> str:
    """The line of numbers shown with frame ``i``: time, smallest quad-quad distance, largest
    tension and slack cables (with a payload), largest position error."""
    s = scene
    d = float(min_quad_distance(s.quads[i:i + 1])[0])
    parts = [f"t = {s.time[i]:6.2f} s", f"min quad–quad {d:5.2f} m"]
    if s.tension is not None:
        parts.append(f"max tension {np.nanmax(s.tension[i]):5.2f} N")
        parts.append(f"slack {int(s.slack[i].sum())}/{s.n}")
    parts.append(f"max |e| {np.nanmax(s.error[i]):5.2f} m")
    return "   ".join(parts)


def _frames(drawing: _Drawing, idx: np.ndarray, progress: bool,
            label: str) -> Iterator[np.ndarray]:
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=idx.size, unit="frame", desc=label, delay=1.0, leave=False,
                   file=sys.stderr)
    try:
        for i in idx:
            yield drawing.frame(int(i))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()


def _write_mp4(frames: Iterator[np.ndarray], tmp: Path, width: int, height: int,
               fps: float) -> None:
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(
        str(tmp), (width, height), fps=fps, codec="libx264", pix_fmt_out="yuv420p",
        quality=6, macro_block_size=2, ffmpeg_log_level="error",
        output_params=["-f", "mp4", "-movflags", "+faststart"])
    writer.send(None)
    try:
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
    finally:
        writer.close()


def _write_gif(frames: Iterator[np.ndarray], tmp: Path, fps: float,
               samples: list[np.ndarray]) -> None:
    """GIF frames on one adaptive palette, made from ``samples`` (frames from the start, the
    middle and the end, so that every colour of the window is in it)."""
    from PIL import Image

    palette = Image.fromarray(np.vstack(samples)).quantize(colors=160,
                                                           method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(frame).quantize(palette=palette, dither=Image.Dither.NONE)
              for frame in frames]
    if not images:
        raise ValueError("no frames to write")
    images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                   duration=round(1000.0 / fps), loop=0, optimize=False, disposal=1)


def write_animation(ds, path: str | Path, *, start: float = 0.0, end: float | None = None,
                    speed: float = 4.0, fps: float = 15.0, width: int = 960,
                    progress: bool = False) -> Animation:
    """Animate the run ``ds`` (a result dataset) into ``path`` (``.mp4`` or ``.gif``).

    Parameters
    ----------
    start, end : the simulated window shown, s (default: the whole run).
    speed : seconds of simulated time per second of video.
    fps : frames per second of the video; a frame every ``speed / fps`` simulated seconds.
    width : pixels; the height is 9/16 of it (both even, as H.264 needs).
    progress : show a progress bar (tqdm, on stderr).

    Raises ValueError for an unknown suffix or a window with no logged sample.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"{path}: the animation is .mp4 or .gif, not {suffix or 'no suffix'!r}")
    scene = run_scene(ds)
    idx = frame_indices(scene.time, start=start, end=end, step=speed / fps)
    if idx.size == 0:
        t_end = float(scene.time[-1]) if scene.time.size else 0.0
        raise ValueError(f"no logged sample between {start:g} s and "
                         f"{'the end' if end is None else f'{end:g} s'} (the run ends at "
                         f"{t_end:g} s)")
    width = max(160, int(width) // 2 * 2)
    height = int(round(width * 9 / 16)) // 2 * 2
    drawing = _Drawing(scene, idx, width, height)

    def writer(tmp: Path) -> None:
        frames = _frames(drawing, idx, progress, path.name)
        if suffix == ".mp4":
            _write_mp4(frames, tmp, width, height, fps)
        else:
            samples = [drawing.frame(int(i)) for i in idx[[0, idx.size // 2, -1]]]
            _write_gif(frames, tmp, fps, samples)

    atomic_write(path, writer)
    return Animation(path, int(idx.size), width, height, float(fps),
                     float(scene.time[idx[0]]), float(scene.time[idx[-1]]))
