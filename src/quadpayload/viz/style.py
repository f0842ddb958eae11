"""What every figure of a run or a comparison shares: the rc style, the palettes, the axis
labels, the figure factory and layout helpers (:func:`header` places the wrapped title, the
subtitle and the legend rows above the panels and moves the panels under them), the reduction of
long series for drawing, and :func:`save_figure`, which writes a figure atomically as a 200 dpi
PNG (for the report) and as vector PDF and SVG (for papers).

The palettes are colour-blind safe (Okabe and Ito's eight colours); where colour stands for a
quad, the quad also has its own line style, so a print in grey still tells the quads apart.

Matplotlib without pyplot: a figure lives on its own Agg canvas (no window, no global figure
registry), so nothing has to be closed and worker processes can draw in parallel.

Long series are reduced for drawing to at most ``MAX_POINTS`` points per line by a min/max
envelope per bucket, which keeps chattering visible as a band instead of aliasing it away.
"""

from __future__ import annotations

import functools
import io
import math
import textwrap
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter

from quadpayload.sim.store import atomic_write

FORMATS = ("png", "pdf", "svg")
MAX_POINTS = 1400          # per drawn line: a min/max pair per pixel column of a panel
PNG_DPI = 200
PNG_COLORS = 256          # the palette of a saved PNG

# one style for every figure (applied while a figure is built and saved)
STYLE = {
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "legend.framealpha": 0.85,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "lines.linewidth": 1.0,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.facecolor": "white",
    "savefig.facecolor": "white",
    "path.simplify": True,
    "path.simplify_threshold": 0.5,
    "agg.path.chunksize": 20000,
    "pdf.compression": 1,   # zlib level 1: the fastest writes, for slightly larger files
    "svg.fonttype": "none",  # text stays text in the SVG (searchable, small)
}

# One palette per role, each colour meaning one thing in every figure, the animation and the
# viewer. Quads: Okabe and Ito's colour-blind safe hues ("Color universal design", 2008).
# Controllers: dark tones from Paul Tol's "muted" scheme and greys, none of them a quad colour,
# so the same colour never names a quad in one figure and a controller in the next. Network
# outputs Θk: stops of the sequential "plasma" map (ordered like k, unlike either of the others).
OKABE_ITO = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000",
             "#F0E442")
QUAD_COLORS = OKABE_ITO[:6]
CONTROLLER_COLORS = {
    "nsmc": "#882255",         # wine
    "smc_known": "#444444",    # dark grey
    "smc_unknown": "#999933",  # olive
    "geometric": "#332288",    # indigo
    "pid": "#117733",          # dark green
    "none": "#999999",         # grey
}
# controllers without an entry (plug-ins) and repeats of a kind in one overlay
EXTRA_COLORS = ("#AA4499", "#44AA99", "#661100", "#6699CC", "#DDCC77", "#CC6677")
OUTPUT_COLORS = ("#0d0887", "#5302a3", "#8b0aa5", "#ba3388", "#dc5d67", "#f58b47")
PAYLOAD_COLOR = "#333333"
DESIGN_COLOR = "#555555"    # the design formation, its distances, the static tension
GROUND_COLOR = "#8a6d3b"    # the ground (the animation's side view, the viewer's plane)
SAFETY_COLOR = "#b00000"
PAPER_COLOR = "#7a5c00"     # the paper's reported values (bands and lines)
# one line style per quad (with its colour in a run's figures, alone in comparisons)
QUAD_STYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 2)))


def controller_color(kind: str) -> str | None:
    """The colour of controller ``kind`` in every comparison (None for a kind without one)."""
    return CONTROLLER_COLORS.get(kind)


def quad_style(i: int) -> dict:
    """Colour and line style of quad ``i`` (0-based)."""
    return {"color": QUAD_COLORS[i % len(QUAD_COLORS)], "ls": QUAD_STYLES[i % len(QUAD_STYLES)]}


# plain Unicode labels: mathtext would be parsed again on every save of every figure
INPUT_LABELS = ("u1 thrust [N]", "u2 = F4 − F2 [N]", "u3 = F3 − F1 [N]", "u4 yaw torque [N·m]")
SURFACE_LABELS = ("s1 (z) [m/s]", "s2 (y, φ) [rad/s]", "s3 (x, θ) [rad/s]", "s4 (ψ) [rad/s]")
LUMPED_LABELS = ("a11·f1 [m/s²]", "a21·f2 + a23·f3 [rad/s²]", "a31·f4 + a33·f5 [rad/s²]",
                 "a41·f6 [rad/s²]")
AXIS_LABELS = ("x error [m]", "y error [m]", "z error [m]")
ANGLE_LABELS = ("roll error φ [rad]", "pitch error θ [rad]", "yaw error ψ [rad]")
TIME_LABEL = "time [s]"


# --- reduction of long series ------------------------------------------------------------------

def decimate(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS):
    """``(t, y)`` reduced to at most ``max_points`` points by a min/max envelope per bucket.

    ``y`` is (T,) or (T, k); columns are reduced independently, so for a 2-D ``y`` the time
    comes back as (M, k), one column per series. Short series are not reduced.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    T = t.size
    if T <= max_points or max_points < 4:
        return (t, y) if y.ndim == 1 else (np.broadcast_to(t[:, None], y.shape), y)
    buckets = (max_points - 2) // 2
    k = int(np.ceil(T / buckets))
    n_full = T // k
    squeeze = y.ndim == 1
    y2 = y[:, None] if squeeze else y
    head = y2[: n_full * k].reshape(n_full, k, -1)
    base = (np.arange(n_full) * k)[:, None]
    i_min = head.argmin(axis=1) + base
    i_max = head.argmax(axis=1) + base
    lo = np.minimum(i_min, i_max)
    hi = np.maximum(i_min, i_max)
    idx = np.stack([lo, hi], axis=1).reshape(2 * n_full, -1)   # (M, k), time-ordered
    first = np.zeros((1, idx.shape[1]), dtype=idx.dtype)
    last = np.full((1, idx.shape[1]), T - 1, dtype=idx.dtype)
    idx = np.vstack([first, idx, last])                          # keep both end points
    cols = np.arange(y2.shape[1])[None, :]
    ty, yy = t[idx], y2[idx, cols]
    if squeeze:
        return ty[:, 0], yy[:, 0]
    return ty, yy


def stride(t: np.ndarray, max_points: int = 1500) -> np.ndarray:
    """Indices for a plain stride decimation (smooth 3D paths), always keeping the last one."""
    step = max(1, int(np.ceil(t.size / max_points)))
    idx = np.arange(0, t.size, step)
    if idx.size and idx[-1] != t.size - 1:
        idx = np.append(idx, t.size - 1)
    return idx


# --- the figure factory and its layout ---------------------------------------------------------

def styled(func):
    """Run a figure function inside the package style (rcParams apply when artists are made)."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(STYLE):
            return func(*args, **kwargs)
    return wrapper


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A figure on its own Agg canvas: no pyplot, no window, nothing global to close."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def panel_figure(rows: int, cols: int = 1, *, width: float = 7.2, row_height: float = 1.9,
                 sharex: bool | str = True, width_ratios=None) -> tuple[Figure, np.ndarray]:
    """A grid of panels (``axes`` is (rows, cols)); :func:`header` later makes room above it
    for the title, subtitle and legend rows."""
    fig = new_figure((width, 1.0 + row_height * rows))
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False,
                        gridspec_kw={"width_ratios": width_ratios} if width_ratios else None)
    h = fig.get_figheight()
    fig.subplots_adjust(left=0.72 / width, right=1.0 - 0.25 / width, top=1.0 - 0.9 / h,
                        bottom=0.5 / h, hspace=0.32, wspace=0.22 if cols > 1 else 0.2)
    return fig, axes


TITLE_PT, SUBTITLE_PT, LEGEND_PT = 11.0, 8.5, 8.0


def _wrap(text: str, width_in: float, points: float, bold: bool = False) -> list[str]:
    """``text`` wrapped to lines that fit ``width_in`` inches at ``points`` (a DejaVu Sans
    character is about 0.6 of the font size wide, bold a little more)."""
    chars = max(20, int(width_in * 72.0 / (points * (0.64 if bold else 0.58))))
    return textwrap.wrap(text, chars) or [""]


def header(fig: Figure, title: str, subtitle: str = "", *, diverged: bool = False,
           handles=(), labels=(), ncol: int | None = None, panel_titles: bool = True) -> None:
    """The wrapped bold title, the subtitle (red when the run diverged) and the legend rows,
    top down, and the panels moved under them (legends outside the data never hide it).

    ``panel_titles``: leave room for the small titles on top of the first row of panels.
    """
    w, h = fig.get_size_inches()
    y = 0.1                                   # inches from the top edge
    lines = _wrap(title, w - 0.3, TITLE_PT, bold=True)
    fig.text(0.5, 1.0 - y / h, "\n".join(lines), ha="center", va="top", fontsize=TITLE_PT,
             fontweight="bold", linespacing=1.15)
    y += len(lines) * TITLE_PT * 1.2 / 72.0 + 0.04
    if subtitle:
        lines = _wrap(subtitle, w - 0.3, SUBTITLE_PT)
        fig.text(0.5, 1.0 - y / h, "\n".join(lines), ha="center", va="top",
                 fontsize=SUBTITLE_PT, color="#b00000" if diverged else "#444444",
                 linespacing=1.15)
        y += len(lines) * SUBTITLE_PT * 1.2 / 72.0 + 0.04
    if handles:
        longest = max(len(str(lab)) for lab in labels)
        entry = (longest * LEGEND_PT * 0.58 + 2.2 * LEGEND_PT + 1.4 * LEGEND_PT) / 72.0
        fits = max(1, int((w - 0.3) / entry))
        ncol = min(ncol or len(handles), fits, len(handles))
        rows = math.ceil(len(handles) / ncol)
        fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 1.0 - y / h),
                   ncol=ncol, fontsize=LEGEND_PT, frameon=False, handlelength=2.2,
                   columnspacing=1.4, borderaxespad=0.0, borderpad=0.1)
        y += rows * LEGEND_PT * 1.45 / 72.0 + 0.06
    y += 0.22 if panel_titles else 0.06
    fig.subplots_adjust(top=1.0 - y / h)


def panel_label(ax, text: str) -> None:
    """A small grey note at the right of a panel's top edge (the paper's figure number)."""
    if text:
        ax.set_title(text, loc="right", fontsize=7.5, color="#666666", pad=2)


def log_axis(ax) -> None:
    """Log y scale with plain tick labels ('1e-03'; the default ones are mathtext)."""
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.0e}"))
    ax.yaxis.set_minor_formatter(NullFormatter())


def legend_entries(axes) -> tuple[list, list[str]]:
    """The labelled artists of every panel, each label once, in the order first drawn."""
    handles, labels = [], []
    for ax in np.ravel(axes):
        for hnd, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab and not lab.startswith("_") and lab not in labels:
                handles.append(hnd)
                labels.append(lab)
    return handles, labels


def finish(fig: Figure, axes: np.ndarray, title: str, subtitle: str = "", *,
           diverged: bool = False, ncol: int | None = None, extra=()) -> Figure:
    """Time labels on the bottom row, and the header with one legend of every panel's
    labelled lines (``extra``: more (handle, label) pairs after them)."""
    for ax in axes[-1]:
        ax.set_xlabel(TIME_LABEL)
    handles, labels = legend_entries(axes)
    for hnd, lab in extra:
        handles.append(hnd)
        labels.append(lab)
    header(fig, title, subtitle, diverged=diverged, handles=handles, labels=labels, ncol=ncol)
    return fig


def inside_canvas(fig: Figure, tolerance_px: float = 1.0) -> bool:
    """True when every artist of ``fig`` (text included) lies on its canvas."""
    renderer = fig.canvas.get_renderer()
    tight = fig.get_tightbbox(renderer)
    box = fig.bbox_inches
    return (tight.x0 >= box.x0 - tolerance_px / fig.dpi and tight.y0 >= box.y0 - tolerance_px
            / fig.dpi and tight.x1 <= box.x1 + tolerance_px / fig.dpi
            and tight.y1 <= box.y1 + tolerance_px / fig.dpi)


# --- saving ------------------------------------------------------------------------------------

def raw_size(n_bytes: int, width: float, height: float) -> tuple[int, int]:
    """(width, height) [px] of an RGBA buffer of ``n_bytes`` rendered from a figure of
    ``width`` x ``height`` px: Agg's canvas is the size rounded one way or the other (a width
    of 3120.67 px gives 3120, one of 10.2 in x 200 dpi = 2039.9999... gives 2040), so take the
    nearest whole width whose rows make up the buffer (a wrong one shears every row)."""
    pixels = n_bytes // 4
    for w in sorted({math.floor(width), math.ceil(width)}, key=lambda w: abs(w - width)):
        if w > 0 and pixels % w == 0 and abs(pixels // w - height) <= 1.0:
            return w, pixels // w
    raise RuntimeError(f"a raw figure of {n_bytes} bytes is no RGBA image of about "
                       f"{width:.2f} x {height:.2f} px")


def _write_png(fig: Figure, path: Path, dpi: int) -> None:
    """The figure rendered at ``dpi`` and stored with a palette of :data:`PNG_COLORS` colours:
    a line figure has few colours beyond its anti-aliasing, and the palette makes the file
    (and the report that embeds it) about a third of the full-colour one."""
    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="raw", dpi=dpi)
    width, height = raw_size(len(buf.getvalue()), fig.get_figwidth() * dpi,
                             fig.get_figheight() * dpi)
    image = Image.frombuffer("RGBA", (width, height), buf.getvalue(), "raw", "RGBA", 0, 1)
    image = image.convert("RGB").quantize(PNG_COLORS, method=Image.Quantize.FASTOCTREE)
    image.save(path, format="png", compress_level=6, dpi=(dpi, dpi))


def save_figure(fig: Figure, stem: str | Path, formats: Sequence[str] = FORMATS, *,
                dpi: int = PNG_DPI) -> list[Path]:
    """Write ``fig`` as ``<stem>.<fmt>`` for every format, each with ``store.atomic_write``
    (a reader never sees half a figure)."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
    with matplotlib.rc_context(STYLE):
        for fmt in formats:
            path = stem.with_name(f"{stem.name}.{fmt}")
            if fmt == "png":
                written.append(atomic_write(path, lambda tmp: _write_png(fig, tmp, dpi)))
            else:
                written.append(atomic_write(
                    path, lambda tmp, fmt=fmt: fig.savefig(tmp, format=fmt, dpi=dpi)))
    return written
