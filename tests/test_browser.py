"""The report and a run's viewer as a reader sees them: headless Chromium (``tests/browser.py``,
over the DevTools protocol) opens ``report.html`` and ``cable-nsmc/view.html`` of a short
study; every image has loaded, the pages log no console error and throw nothing; the viewer
draws the ground, the design polygon and the cable-tension panel beside the error and thrust
panels, with a frame at least every 0.1 s of the run's transient; and dragging the viewer's
slider changes the scene (the quads' positions and the pixels of the 3D view).

Skipped, with the reason, only where no Chromium is installed (``.ci/run`` installs Debian's
``chromium``) or the DevTools client ``websocket-client`` (the ``test`` extra) is missing.
"""

from __future__ import annotations

import itertools

import pytest
from browser import Browser, find_browser

from quadpayload.study.reproduce import reproduce

pytest.importorskip("websocket", reason="websocket-client (the 'test' extra) drives Chromium")
EXECUTABLE = find_browser()
pytestmark = pytest.mark.skipif(
    EXECUTABLE is None, reason="no Chromium on PATH: .ci/run installs Debian's 'chromium' "
                               "(apt-get install -y chromium)")

RUN = "cable-nsmc"


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("browser") / "study"
    reproduce(out, only=[RUN], t_final=2.0, jobs=1)
    return out


@pytest.fixture(scope="module")
def page():
    browser = Browser(EXECUTABLE)
    tab = browser.new_page()
    yield tab
    tab.close()
    browser.close()


def test_report_images_load_without_console_errors(study, page):
    page.open((study / "report.html").as_uri())
    images = page.evaluate("Array.from(document.images).map(i => [i.currentSrc.slice(0, 15), "
                           "i.complete, i.naturalWidth])")
    assert len(images) >= 3                              # the run's figures and its GIF
    assert {src for src, _, _ in images} >= {"data:image/png;", "data:image/gif;"}
    assert all(done and width > 0 for _, done, width in images), images
    links = page.evaluate("Array.from(document.querySelectorAll('a')).map(a => "
                          "a.getAttribute('href'))")
    assert f"{RUN}/view.html" in links
    assert any(link.endswith(".pdf") for link in links)
    assert page.errors() == []


SCENE = "document.getElementById('quadpayload-view')"
QUADS = f"JSON.stringify({SCENE}.data.find(t => t.name === 'quads').x)"


def _box(page, selector: str) -> dict:
    return page.evaluate(f"(() => {{ const r = document.querySelector('{selector}')"
                         f".getBoundingClientRect(); return {{x: r.x, y: r.y, "
                         f"width: r.width, height: r.height}}; }})()")


def test_viewer_draws_the_ground_the_design_and_the_tensions(study, page):
    page.open((study / RUN / "view.html").as_uri())
    page.wait_until(f"{SCENE} && {SCENE}._fullLayout && "
                    f"{SCENE}.querySelector('.gl-container canvas') !== null")
    drawn = page.evaluate(f"{SCENE}._fullData.filter(t => t.visible === true)"
                          f".map(t => [t.name, t.type])")
    assert ["ground", "mesh3d"] in drawn and ["design polygon", "scatter3d"] in drawn
    # three time-series panels, the last the cable tensions, each with its cursor
    panels = page.evaluate(f"Array.from({SCENE}.querySelectorAll('.cartesianlayer .subplot'))"
                           f".map(g => g.getAttribute('class'))")
    assert sorted(panels) == ["subplot x2y2", "subplot x3y3", "subplot xy"]
    headings = page.evaluate(f"Array.from({SCENE}.querySelectorAll('.annotation-text'))"
                             f".map(a => a.textContent)")
    assert any(h.startswith("cable tension per quad") for h in headings), headings
    assert page.evaluate(f"{SCENE}._fullData.filter(t => t.name === 'now').length") == 3
    labels = page.evaluate(f"{SCENE}._fullLayout.sliders[0].steps.map(s => s.label)")
    gaps = [float(b) - float(a) for a, b in itertools.pairwise(labels)]
    assert labels[0] == "0.00" and max(gaps) <= 0.1 + 1e-9
    assert page.errors() == []


@pytest.mark.slow   # drives the viewer's time slider in the browser, frame by frame
def test_viewer_slider_changes_the_scene(study, page):
    page.open((study / RUN / "view.html").as_uri())
    page.wait_until(f"{SCENE} && {SCENE}._fullLayout && "
                    f"document.querySelector('.slider-grip-rect') !== null")
    page.wait_until(f"{SCENE}.querySelector('.gl-container canvas') !== null")
    scene = _box(page, "#quadpayload-view .gl-container canvas")
    before_quads = page.evaluate(QUADS)
    before_pixels = page.screenshot(scene)
    grip, rail = _box(page, ".slider-grip-rect"), _box(page, ".slider-rail-rect")
    start = (grip["x"] + grip["width"] / 2, grip["y"] + grip["height"] / 2)
    page.drag(start, (rail["x"] + 0.7 * rail["width"], start[1]))
    page.wait_until(f"{SCENE}._fullLayout.sliders[0].active > 0")
    page.wait_until(f"{QUADS} !== {before_quads!r}")
    active = page.evaluate(f"{SCENE}._fullLayout.sliders[0].active")
    steps = page.evaluate(f"{SCENE}._fullLayout.sliders[0].steps.length")
    assert 0.5 * steps < active < 0.9 * steps        # where the drag let go
    assert page.screenshot(scene) != before_pixels
    assert page.errors() == []
