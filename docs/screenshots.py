"""Regenerate the pictures in docs/figures from a study folder (``quadpayload reproduce``'s
output): the screenshots, in headless Chromium driven as the browser tests drive it
(``tests/browser.py``), and the figures the docs show.

- ``viewer.png``: a run's viewer (default ``cable-nsmc/view.html``) at one instant;
- ``report_top.png``: the top of ``report.html``, as a reader first sees it;
- ``animation_frame.png``: a still of the run's animation at the same instant;
- every other PNG already in docs/figures but ``crosscheck.png`` (``docs/crosscheck_figure.py``):
  the study's figure of the same name, copied.

    python docs/screenshots.py RESULTS_DIR [--run cable-nsmc] [--at 3.0] [--out docs/figures]

Needs Chromium on PATH and ``websocket-client`` (the ``test`` extra). Each PNG is stored with
a palette of 256 colours (a screenshot has few), written to a temporary name and renamed.
"""

from __future__ import annotations

import argparse
import io
import sys
import time
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent / "tests"))   # the DevTools client of the browser tests

from browser import Browser, Page, find_browser  # noqa: E402

WIDTH, HEIGHT = 1400, 900       # the window, CSS pixels
PLOT = "document.getElementById('quadpayload-view')"
SETTLE_S = 1.5                  # for WebGL to draw the scene after the last change


def _save_png(data: bytes, path: Path) -> Path:
    from PIL import Image

    image = Image.open(io.BytesIO(data)).convert("RGB").quantize(256)
    tmp = path.with_name(f".{path.name}.tmp")
    image.save(tmp, format="PNG", optimize=True)
    tmp.replace(path)
    return path


def viewer_at(page: Page, view: Path, at: float) -> float:
    """Open the viewer ``view`` and show the frame nearest to ``at`` (s); returns its time."""
    page.open(view.as_uri())
    page.wait_until(f"{PLOT} && {PLOT}._fullLayout && "
                    f"{PLOT}.querySelector('.gl-container canvas') !== null")
    names = page.evaluate(f"{PLOT}._fullLayout.sliders[0].steps.map(s => s.label)")
    best = min(range(len(names)), key=lambda k: abs(float(names[k]) - at))
    page.evaluate(f"Plotly.animate({PLOT}, [{names[best]!r}], {{mode: 'immediate', "
                  f"frame: {{duration: 0, redraw: true}}, transition: {{duration: 0}}}})")
    page.wait_until(f"{PLOT}._fullLayout.sliders[0].active === {best}")
    time.sleep(SETTLE_S)
    return float(names[best])


def report_top(page: Page, report: Path) -> None:
    """Open the report at its top."""
    page.open(report.as_uri())
    page.wait_until("document.readyState === 'complete'")
    page.evaluate("window.scrollTo(0, 0)")
    time.sleep(0.5)


SCREENSHOTS = ("viewer.png", "report_top.png", "animation_frame.png")
OWN_SCRIPT = ("crosscheck.png",)   # docs/crosscheck_figure.py draws it


def copy_figures(results: Path, out: Path) -> list[Path]:
    """Every PNG of ``out`` but the screenshots, replaced by the study's figure of that name."""
    copied = []
    for png in sorted(out.glob("*.png")):
        source = results / "figures" / png.name
        if png.name in SCREENSHOTS + OWN_SCRIPT:
            continue
        if not source.is_file():
            raise FileNotFoundError(f"{source}: the study has no figure {png.name} for the docs")
        tmp = png.with_name(f".{png.name}.tmp")
        tmp.write_bytes(source.read_bytes())
        copied.append(tmp.replace(png))
    return copied


def animation_still(results: Path, run: str, at: float, path: Path) -> Path:
    """The animation's frame of ``run`` nearest to ``at`` s, as the docs show it."""
    from quadpayload.sim.store import load_result
    from quadpayload.viz.animate import frame_figure
    from quadpayload.viz.style import save_figure

    fig = frame_figure(load_result(results / run), at)
    save_figure(fig, path.with_suffix(""), ("png",), dpi=100)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", type=Path, metavar="RESULTS_DIR",
                        help="a study folder: report.html and <run>/view.html")
    parser.add_argument("--run", default="cable-nsmc", help="the run whose viewer is shown")
    parser.add_argument("--at", type=float, default=3.0, help="the viewer's instant, s")
    parser.add_argument("--out", type=Path, default=DOCS / "figures",
                        help="the folder of the PNGs (default: docs/figures)")
    args = parser.parse_args(argv)
    view, report = args.results / args.run / "view.html", args.results / "report.html"
    for path in (view, report):
        if not path.is_file():
            parser.error(f"no such file: {path}")
    executable = find_browser()
    if executable is None:
        parser.error("no Chromium on PATH (apt-get install -y chromium)")
    browser = Browser(executable, width=WIDTH, height=HEIGHT)
    try:
        page = browser.new_page()
        shown = viewer_at(page, view, args.at)
        print(f"written  {_save_png(page.screenshot(), args.out / 'viewer.png')}"
              f"  ({args.run} at t = {shown:g} s)")
        errors = page.errors()
        report_top(page, report)
        print(f"written  {_save_png(page.screenshot(), args.out / 'report_top.png')}")
        errors += page.errors()
        page.close()
    finally:
        browser.close()
    still = animation_still(args.results, args.run, args.at, args.out / "animation_frame.png")
    print(f"written  {still}")
    for path in copy_figures(args.results, args.out):
        print(f"copied   {path}")
    if errors:
        print("the pages logged errors:\n  " + "\n  ".join(errors), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
