"""The report and a run's viewer as a reader sees them: headless Chromium (``tests/browser.py``,
over the DevTools protocol) opens ``report.html`` and ``cable-nsmc/view.html`` of a short
study; every image has loaded, the pages log no console error and throw nothing; the report
opens on its key findings, a claim's link to its figure scrolls to that figure, a wide table
scrolls sideways inside the page; the viewer draws the ground, the design polygon and the
cable-tension panel beside the error and thrust panels, with a frame at least every 0.1 s of
the run's transient; and dragging the viewer's slider changes the scene (the quads' positions
and the pixels of the 3D view).

Skipped, with the reason, only where no Chromium is installed (``.ci/run`` installs Debian's
``chromium``) or the DevTools client ``websocket-client`` (the ``test`` extra) is missing.
"""

from __future__ import annotations

import itertools
import json

import pytest
from browser import Browser, find_browser

from quadpayload.study.reproduce.study import reproduce

pytest.importorskip("websocket", reason="websocket-client (the 'test' extra) drives Chromium")
EXECUTABLE = find_browser()
# every check drives a headless Chromium over a study's report or viewer, end to end
pytestmark = [pytest.mark.slow, pytest.mark.skipif(
    EXECUTABLE is None, reason="no Chromium on PATH: .ci/run installs Debian's 'chromium' "
                               "(apt-get install -y chromium)")]

RUN = "cable-nsmc"
# a run beyond the paper on the same compiled kernels: its claim is evaluated and linked
CLAIMED = "cable-nsmc-tilt"


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("browser") / "study"
    reproduce(out, only=[RUN, CLAIMED], t_final=2.0, jobs=1)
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


def test_report_opens_on_its_key_findings(study, page):
    page.open((study / "report.html").as_uri())
    box = page.evaluate(
        "(() => { const b = document.getElementById('key-findings'); if (!b) return null; "
        "const r = b.getBoundingClientRect(), s = getComputedStyle(b); return {top: r.top, "
        "height: r.height, shown: s.display !== 'none' && s.visibility !== 'hidden', "
        "screen: innerHeight, items: b.querySelectorAll('li').length, first: "
        "!!(b.compareDocumentPosition(document.getElementById('contents')) & "
        "Node.DOCUMENT_POSITION_FOLLOWING), text: b.innerText}; })()")
    assert box is not None, "no key-findings box"
    assert box["shown"] and box["height"] > 0 and box["items"] >= 2
    assert 0 <= box["top"] < box["screen"] / 2        # on the first screen, near its top
    assert box["first"]                                # before the table of contents
    assert "Claims of the paper" in box["text"] and "not met" in box["text"]


def test_a_claims_link_scrolls_to_its_figure(study, page):
    page.open((study / "report.html").as_uri())
    links = page.evaluate("Array.from(document.querySelectorAll('#key-findings a, "
                          "tr[id^=\"claim-\"] a')).map(a => a.getAttribute('href'))"
                          ".filter(h => h.startsWith('#figure-'))")
    assert links, "no claim links a figure"
    for href in set(links):     # each goes to a figure of the page whose image has loaded
        assert page.evaluate(f"(() => {{ const f = document.getElementById('{href[1:]}'); "
                             f"return !!f && f.tagName === 'FIGURE' && "
                             f"f.querySelector('img').naturalWidth > 0; }})()"), href
    href = links[0]
    assert page.evaluate("scrollY") == 0
    page.evaluate(f"document.querySelector('#key-findings a[href=\"{href}\"]').click()")
    page.wait_until(f"location.hash === '{href}'")
    where = page.evaluate(f"(() => {{ const r = document.getElementById('{href[1:]}')"
                          f".getBoundingClientRect(); return {{top: r.top, y: scrollY, "
                          f"screen: innerHeight}}; }})()")
    assert where["y"] > 0 and -2 <= where["top"] < where["screen"] / 2, where


def test_a_wide_table_scrolls_inside_the_page(study, page):
    page.open((study / "report.html").as_uri())
    sizes = page.evaluate(
        "JSON.stringify({page: [document.documentElement.scrollWidth, "
        "document.documentElement.clientWidth], boxes: Array.from(document.querySelectorAll("
        "'.table-scroll')).map(c => [c.querySelector('tr').cells.length, c.scrollWidth, "
        "c.clientWidth])})")
    sizes = json.loads(sizes)
    wide = [b for b in sizes["boxes"] if b[0] >= 15]   # the summary of the runs: 16 columns
    assert wide and all(scroll > shown for _, scroll, shown in wide), sizes
    assert sizes["page"][0] <= sizes["page"][1], sizes  # the page itself does not overflow
    moved = page.evaluate("(() => { const c = Array.from(document.querySelectorAll("
                          "'.table-scroll')).find(c => c.scrollWidth > c.clientWidth); "
                          "c.scrollLeft = 200; return c.scrollLeft; })()")
    assert moved > 0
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
