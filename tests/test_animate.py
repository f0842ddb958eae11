"""``quadpayload animate``: an MP4 and a GIF of the shipped cable NSMC run (a 1 s run, the
shared ``cable_nsmc_folder`` fixture) with the frame count and the size asked for; the paper plant
(no payload) animates too; bad input exits 2 with one line naming the argument, a failure
inside exits 3; the frame times and the numbers shown, against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from quadpayload.sim.store import load_result
from quadpayload.viz.animate import FIGURE_SIZE, frame_figure, key_numbers, write_animation
from quadpayload.viz.scene import frame_indices, min_quad_distance, run_scene

# --speed 1 --fps 10 over the 1 s run: a frame every 0.1 s, t = 0, 0.1, ..., 1.0
FRAMES, WIDTH, HEIGHT = 11, 320, 180


@pytest.mark.parametrize("suffix", ["mp4", "gif"])
def test_animate_writes_the_frames_and_size_asked_for(run_cli, cable_nsmc_folder, tmp_path,
                                                      suffix):
    out = tmp_path / f"formation.{suffix}"
    code, stdout, err = run_cli("animate", str(cable_nsmc_folder), "--out", str(out),
                                "--speed", "1", "--fps", "10", "--width", str(WIDTH),
                                "--quiet")
    assert (code, err) == (0, "")
    assert f"{FRAMES} at 10 fps, {WIDTH} x {HEIGHT} px" in stdout
    if suffix == "mp4":
        import imageio_ffmpeg

        assert out.read_bytes()[4:8] == b"ftyp"                       # an MP4 container
        frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
        meta = next(imageio_ffmpeg.read_frames(str(out)))
        assert frames == FRAMES and seconds == pytest.approx(FRAMES / 10, abs=0.05)
        assert tuple(meta["size"]) == (WIDTH, HEIGHT)
    else:
        from PIL import Image

        with Image.open(out) as gif:
            assert (gif.format, gif.n_frames, gif.size) == ("GIF", FRAMES, (WIDTH, HEIGHT))
            assert gif.info["duration"] == 100                          # ms, 10 fps
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]   # no temporary file


def test_the_paper_plant_animates_without_payload(paper_nsmc_folder, tmp_path):
    ds = load_result(paper_nsmc_folder)
    made = write_animation(ds, tmp_path / "p1.gif", end=0.5, speed=1.0, fps=4, width=200)
    assert (made.frames, made.width, made.height) == (3, 200, 112)   # t = 0, 0.25, 0.5
    assert "tension" not in key_numbers(run_scene(ds), 0)


@pytest.mark.parametrize(("argv", "names"), [
    (["--out", "f.avi"], "--out"),
    (["--out", "f.gif", "--fps", "0"], "--fps"),
    (["--out", "f.gif", "--start", "-1"], "--start"),
    (["--out", "f.gif", "--start", "0.5", "--end", "0.2"], "--end"),
    (["--out", "f.gif", "--start", "50"], "--start"),
    (["--out", "f.gif", "--width", "100"], "--width"),
])
def test_bad_input_exits_2_naming_the_argument(run_cli, cable_nsmc_folder, tmp_path, argv,
                                               names):
    argv = [a if not a.startswith("f.") else str(tmp_path / a) for a in argv]
    code, out, err = run_cli("animate", str(cable_nsmc_folder), *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("quadpayload: error:") and names in err
    assert list(tmp_path.iterdir()) == []


def test_a_folder_without_a_result_exits_2(run_cli, tmp_path):
    code, _, err = run_cli("animate", str(tmp_path), "--out", str(tmp_path / "f.gif"))
    assert code == 2 and "not a run folder" in err and err.count("\n") == 1


def test_an_internal_failure_exits_3(run_cli, cable_nsmc_folder, tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("ffmpeg went away")

    monkeypatch.setattr("quadpayload.viz.animate.write_animation", broken)
    code, _, err = run_cli("animate", str(cable_nsmc_folder), "--out", str(tmp_path / "f.mp4"))
    assert code == 3 and "internal error" in err and "ffmpeg went away" in err


def test_frame_indices_pick_the_nearest_samples():
    time = np.arange(0.0, 1.001, 0.01)            # logged every 10 ms
    # every 0.25 s from 0.1 s: 0.1, 0.35, 0.6, 0.85 -> samples 10, 35, 60, 85
    assert frame_indices(time, start=0.1, step=0.25).tolist() == [10, 35, 60, 85]
    # a step finer than the log: each sample once
    assert frame_indices(time, start=0.0, end=0.03, step=0.004).tolist() == [0, 1, 2, 3]
    assert frame_indices(time, start=2.0, step=0.1).size == 0


def test_key_numbers_of_a_hand_made_instant(cable_nsmc_folder):
    s = run_scene(load_result(cable_nsmc_folder))
    # an equilateral triangle of side 2 m and one quad 0.5 m above the first: 0.5 m apart
    quads = np.array([[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, np.sqrt(3.0), 0.0]],
                      [[0.0, 0.0, 0.0], [0.0, 0.0, 0.5], [1.0, np.sqrt(3.0), 0.0]]])
    assert min_quad_distance(quads) == pytest.approx([2.0, 0.5])
    i = 50
    text = key_numbers(s, i)
    assert f"t = {s.time[i]:6.2f} s" in text
    assert f"max tension {np.max(s.tension[i]):5.2f} N" in text
    assert f"slack {int(s.slack[i].sum())}/3" in text


def test_every_label_of_a_frame_is_inside_it(cable_nsmc_folder):
    fig = frame_figure(load_result(cable_nsmc_folder), 0.5, width=480)
    fig.canvas.draw()
    box = fig.get_tightbbox(fig.canvas.get_renderer())     # inches, every artist's text too
    assert box.x0 >= 0.0 and box.y0 >= 0.0
    assert box.x1 <= FIGURE_SIZE[0] and box.y1 <= FIGURE_SIZE[1]
    texts = [t.get_text() for t in fig.texts]
    assert any(t.startswith("t =   0.50 s") for t in texts)
    labels = {ax.get_xlabel() for ax in fig.axes} | {ax.get_ylabel() for ax in fig.axes}
    assert {"x − leader's desired x [m]", "y − leader's desired y [m]",
            "z − leader's desired z [m]", "cable tension [N]"} <= labels
