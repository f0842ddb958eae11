"""``quadpayload view``: the viewer of a run is one self-contained page (plotly.js inside,
nothing loaded from elsewhere) whose slider steps are its frames, dense in the transient and
sparse at rest; whose frames hold the scene in the frame that follows the leader, over the
ground and beside the design polygon; and whose time cursors follow the slider in the error,
thrust and (on the cable plant only) tension panels. The paper plant (no payload) has no
payload or cable traces; bad input exits 2. The report's blocks that link the viewers and the
figures' PDFs render in HTML and Markdown."""

from __future__ import annotations

import re

import numpy as np
import pytest
import xarray as xr

from quadpayload.sim.store import load_result
from quadpayload.viz.viewer import MAX_FRAMES, view_figure, view_html


@pytest.fixture(scope="module")
def cable(cable_nsmc_folder):
    return load_result(cable_nsmc_folder)


@pytest.fixture(scope="module")
def paper(paper_nsmc_folder):
    return load_result(paper_nsmc_folder)


def _trace(fig: dict, name: str) -> int:
    return next(k for k, t in enumerate(fig["data"]) if t.get("name") == name)


def _times(fig: dict) -> np.ndarray:
    return np.array([float(f["name"]) for f in fig["frames"]])


def _in_frame(frame: dict, trace: int) -> dict:
    return frame["data"][frame["traces"].index(trace)]


def _transient_run(t_final: float = 120.0, dt: float = 0.01) -> xr.Dataset:
    """A made-up cable-plant result: three quads that swing about their places and settle
    within 4 s while the cables go slack and taut, then rest; the leader climbs from the
    ground to 8 m in the first 8 s."""
    t = np.arange(0.0, t_final + dt / 2, dt)
    place = np.array([[0.0, 0.0, 0.0], [-1.7, -3.0, 0.0], [1.7, -3.0, 0.0]])
    swing = (np.exp(-t / 0.8) * np.sin(2 * np.pi * 1.5 * t))[:, None, None] * \
        np.array([1.0, -0.6, 0.4])
    leader = np.stack([t, np.zeros_like(t), 8.0 * np.clip(t / 8.0, 0.0, 1.0)], axis=-1)
    position_d = leader[:, None, :] + place
    position = position_d + swing
    payload_d = leader + np.array([0.0, -2.0, -3.5])
    payload = payload_d + 0.5 * swing[:, 0]
    slack = (t < 3.0)[:, None] & (np.sin(2 * np.pi * 3 * t)[:, None] > 0) & np.ones((1, 3),
                                                                                bool)
    tension = np.where(slack, 0.0, 2.0 + np.exp(-t / 0.8)[:, None] * np.ones((1, 3)))
    u = np.zeros((t.size, 3, 4))
    u[:, :, 0] = 12.0 + 5 * swing[:, :, 0]
    dims = ("time", "quad", "axis")
    return xr.Dataset(
        {"position": (dims, position), "position_d": (dims, position_d),
         "position_error": (dims, position_d - position), "u": (("time", "quad", "input"), u),
         "payload_position": (("time", "axis"), payload),
         "payload_position_d": (("time", "axis"), payload_d),
         "tension": (("time", "quad"), tension), "slack": (("time", "quad"), slack.astype("i1"))},
        coords={"time": t}, attrs={"scenario_name": "made-up", "plant": "cable",
                                    "controller": "nsmc"})


@pytest.fixture(scope="module")
def transient():
    return _transient_run()


def test_frames_are_dense_in_the_transient_and_sparse_at_rest(transient):
    times = _times(view_figure(transient))
    assert times[0] == 0.0 and times[-1] == 120.0 and times.size <= MAX_FRAMES
    gaps = np.diff(times)
    assert gaps[times[1:] <= 4.0].max() <= 0.1 + 1e-9          # >= 10 Hz in the transient
    assert gaps.max() <= 2.0 + 0.05 + 1e-9                       # and still a frame per 2 s
    assert (times > 20).sum() < (times < 4).sum()                # the rest gets fewer
    # a smaller budget is kept, and spent on the transient first
    small = _times(view_figure(transient, max_frames=120))
    assert small.size <= 120 and (small < 4).sum() > small.size / 3


def test_frames_hold_the_scene_in_the_leader_frame(cable):
    fig = view_figure(cable, max_frames=6)
    frames, steps = fig["frames"], fig["layout"]["sliders"][0]["steps"]
    times = _times(fig)
    assert len(frames) <= 6 and times[0] == 0.0 and times[-1] == 1.0
    assert [s["args"][0] for s in steps] == [[f["name"]] for f in frames]
    quads, payload = _trace(fig, "quads"), _trace(fig, "payload")
    frame = frames[len(frames) // 2]
    at = float(frame["name"])
    i = int(np.argmin(np.abs(cable["time"].values - at)))
    leader_d = cable["position_d"].values[i, 0]
    data = _in_frame(frame, quads)
    expected = cable["position"].values[i] - leader_d
    assert np.allclose([data["x"], data["y"], data["z"]], expected.T, atol=1e-4)
    data = _in_frame(frame, payload)
    expected = cable["payload_position"].values[i] - leader_d
    assert np.allclose([data["x"][0], data["y"][0], data["z"][0]], expected, atol=1e-4)
    # the time cursors of the three panels stand at the frame's time
    cursors = [k for k, t in enumerate(fig["data"]) if t.get("name") == "now"]
    assert [_in_frame(frame, k)["x"] for k in cursors] == [[at, at]] * 3
    # the cables are dashed exactly when slack
    cables = [d for d in frame["data"] if "line" in d and "dash" in d["line"]]
    slack = cable["slack"].values[i].astype(bool)
    assert [c["line"]["dash"] == "dash" for c in cables] == slack.tolist()


def test_the_ground_and_the_design_polygon_are_drawn(transient, cable, paper):
    fig = view_figure(transient, max_frames=200)
    ground, design = fig["data"][_trace(fig, "ground")], fig["data"][_trace(fig, "design polygon")]
    assert ground["type"] == "mesh3d" and ground["z"] == [0.0] * 4    # the leader starts on it
    # the leader climbs: the ground sinks in its frame, frame by frame
    frame = next(f for f in fig["frames"] if float(f["name"]) >= 4.0)
    z = _in_frame(frame, _trace(fig, "ground"))["z"]
    assert z == pytest.approx([-8.0 * float(frame["name"]) / 8.0] * 4, abs=0.06)
    # the design: the desired polygon closed, then the desired cables down to the payload's
    # desired position; it stands still in the leader's frame, so it is drawn once
    ring = np.array([design["x"][:4], design["y"][:4], design["z"][:4]]).T
    assert np.allclose(ring, [[0, 0, 0], [-1.7, -3, 0], [1.7, -3, 0], [0, 0, 0]], atol=1e-4)
    assert design["x"][4] is None and [design["x"][6], design["y"][6], design["z"][6]] == \
        pytest.approx([0.0, -2.0, -3.5])
    assert all(_trace(fig, "design polygon") not in f["traces"] for f in fig["frames"])
    # the paper's plant: the polygon alone, and the ground
    fig = view_figure(paper, max_frames=4)
    design = fig["data"][_trace(fig, "design polygon")]
    assert len(design["x"]) == 4 and None not in design["x"]
    expected = paper["position_d"].values[0] - paper["position_d"].values[0, 0]
    assert np.allclose(np.array([design["x"], design["y"], design["z"]]).T[:3], expected,
                       atol=1e-4)
    assert fig["data"][_trace(fig, "ground")]["z"] == pytest.approx(
        [-float(paper["position_d"].values[0, 0, 2])] * 4, abs=1e-4)


def _panel_headings(fig: dict) -> list[str]:
    return [a["text"] for a in fig["layout"]["annotations"]]


def test_the_tension_panel_is_on_the_cable_plant_only(transient, cable, paper):
    fig = view_figure(transient, max_frames=100)
    headings = _panel_headings(fig)
    assert len(headings) == 3 and headings[2].startswith("cable tension per quad")
    tension = [t for t in fig["data"] if "cable tension" in t.get("hovertemplate", "")]
    assert [t["yaxis"] for t in tension] == ["y3"] * 3
    assert max(max(t["y"]) for t in tension) == pytest.approx(3.0, abs=0.01)
    assert fig["layout"]["yaxis3"]["range"][0] == 0.0
    assert "xaxis3" in fig["layout"] and "yaxis4" not in fig["layout"]
    assert len(_panel_headings(view_figure(cable, max_frames=4))) == 3
    fig = view_figure(paper, max_frames=4)
    assert len(_panel_headings(fig)) == 2 and "yaxis3" not in fig["layout"]
    assert not [t for t in fig["data"] if "tension" in t.get("hovertemplate", "")]


def test_frames_of_a_finely_logged_run_have_distinct_names(cable):
    fine = cable.isel(time=slice(0, 6)).assign_coords(time=np.arange(6) * 0.001)
    names = [f["name"] for f in view_figure(fine)["frames"]]
    assert names == ["0.000", "0.001", "0.002", "0.003", "0.004", "0.005"]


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
