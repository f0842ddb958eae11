"""``quadpayload view``: the viewer of a run is one self-contained page (plotly.js inside,
nothing loaded from elsewhere) whose slider steps are its frames, whose frames hold the scene in
the frame that follows the leader, and whose time cursors follow the slider; the paper plant
(no payload) has no payload or cable traces; bad input exits 2. The report's blocks that link
the viewers and the figures' PDFs render in HTML and Markdown."""

from __future__ import annotations

import re

import numpy as np
import pytest

from quadpayload.sim.store import load_result
from quadpayload.viz.viewer import view_figure, view_html


@pytest.fixture(scope="module")
def cable(cable_nsmc_folder):
    return load_result(cable_nsmc_folder)


def _trace(fig: dict, name: str) -> int:
    return next(k for k, t in enumerate(fig["data"]) if t.get("name") == name)


def test_frames_hold_the_scene_in_the_leader_frame(cable):
    fig = view_figure(cable, max_frames=6)
    frames, steps = fig["frames"], fig["layout"]["sliders"][0]["steps"]
    # 1 s run, at most 6 frames: one every 0.2 s
    assert [f["name"] for f in frames] == ["0.00", "0.20", "0.40", "0.60", "0.80", "1.00"]
    assert [s["args"][0] for s in steps] == [[f["name"]] for f in frames]
    quads, payload = _trace(fig, "quads"), _trace(fig, "payload")
    i = int(np.argmin(np.abs(cable["time"].values - 0.6)))
    frame = frames[3]
    leader_d = cable["position_d"].values[i, 0]
    for trace, data in zip(frame["traces"], frame["data"], strict=True):
        if trace == quads:
            expected = cable["position"].values[i] - leader_d
            assert np.allclose([data["x"], data["y"], data["z"]], expected.T, atol=1e-4)
        if trace == payload:
            expected = cable["payload_position"].values[i] - leader_d
            assert np.allclose([data["x"][0], data["y"][0], data["z"][0]], expected, atol=1e-4)
    # the two time cursors stand at the frame's time, the cables are dashed exactly when slack
    assert [d["x"] for d in frame["data"][-2:]] == [[0.6, 0.6], [0.6, 0.6]]
    cables = [d for d in frame["data"] if "line" in d and "dash" in d["line"]]
    slack = cable["slack"].values[i].astype(bool)
    assert [c["line"]["dash"] == "dash" for c in cables] == slack.tolist()


def test_frames_of_a_finely_logged_run_have_distinct_names(cable):
    fine = cable.isel(time=slice(0, 6)).assign_coords(time=np.arange(6) * 0.001)
    names = [f["name"] for f in view_figure(fine)["frames"]]
    assert names == ["0.0000", "0.0010", "0.0020", "0.0030", "0.0040", "0.0050"]


def test_the_page_is_self_contained(cable, tmp_path, run_cli, cable_nsmc_folder):
    out = tmp_path / "view.html"
    code, stdout, err = run_cli("view", str(cable_nsmc_folder), "--out", str(out),
                                "--frames", "10")
    assert (code, err) == (0, "") and str(out) in stdout
    page = out.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]+src=", page) and "<link" not in page
    assert "Plotly.newPlot" in page and len(page) > 1_000_000     # plotly.js inline
    assert len(re.findall(r'"method":\s*"animate"', page)) == 10 + 2   # steps, play, pause
    assert sorted(p.name for p in tmp_path.iterdir()) == ["view.html"]


def test_the_paper_plant_has_no_payload_or_cables(paper_nsmc_folder):
    fig = view_figure(load_result(paper_nsmc_folder), max_frames=4)
    names = {t.get("name") for t in fig["data"]}
    assert {"quads", "desired"} <= names
    assert not {n for n in names if n and ("payload" in n or "cable" in n)}
    assert "<html>" in view_html(load_result(paper_nsmc_folder), max_frames=2)


@pytest.mark.parametrize(("argv", "says"), [
    (["--out", "v.txt"], "--out"), (["--out", "v.html", "--frames", "0"], "--frames")])
def test_bad_input_exits_2(run_cli, cable_nsmc_folder, tmp_path, argv, says):
    argv = [str(tmp_path / a) if a.startswith("v.") else a for a in argv]
    code, out, err = run_cli("view", str(cable_nsmc_folder), *argv)
    assert code == 2 and out == "" and says in err and err.count("\n") == 1
    code, _, err = run_cli("view", str(tmp_path / "missing"), "--out", str(tmp_path / "v.html"))
    assert code == 2 and "no such file" in err


def test_report_blocks_link_pdfs_and_viewers(tmp_path):
    from quadpayload.study import render
    from quadpayload.study.document import Document, Figure, Links, Section

    (tmp_path / "figures").mkdir()
    for name in ("a_inputs.png", "a_inputs.pdf", "b_inputs.png", "a_animation.gif"):
        (tmp_path / "figures" / name).write_bytes(b"x")
    doc = Document("t", [], [Section("views", [
        Figure("figures/a_inputs.png", "with its PDF"),
        Figure("figures/b_inputs.png", "PNG only"),
        Figure("figures/a_animation.gif", "an animation"),
        Links((("a: 3D viewer", "a/view.html"),), lead="viewers:")])])
    page = render.html(doc, tmp_path, "t")
    assert re.findall(r'href="([^"#]+)"', page) == ["figures/a_inputs.pdf", "a/view.html"]
    assert "data:image/gif;base64," in page
    md = render.markdown(doc)
    assert "([PDF](figures/a_inputs.pdf))" in md and "- [a: 3D viewer](a/view.html)" in md
    assert "a_animation.pdf" not in md
    with pytest.raises(ValueError, match="inside the study folder"):
        Links((("x", "../elsewhere.html"),))
