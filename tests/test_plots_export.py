"""Figures (``quadpayload plot``) and exports (``quadpayload export``) of one result file.

A short cable-plant NSMC run holds every variable (payload, tensions, network weights); the
first simulation in a fresh process compiles the numba kernels (cached on disk after)."""

from __future__ import annotations

import csv

import numpy as np
import pytest
import scipy.io
import xarray as xr

from quadpayload import cli
from quadpayload.sim.store import load_result
from quadpayload.viz import compare, run_figures, style
from quadpayload.viz.export import default_output, read_csv_variable


@pytest.fixture(scope="module")
def result_nc(cable_nsmc_folder):
    return cable_nsmc_folder / "result.nc"


@pytest.fixture(scope="module")
def ds(result_nc):
    return load_result(result_nc)


# --- plots -------------------------------------------------------------------------------------

def test_decimate_keeps_the_envelope():
    t = np.linspace(0.0, 120.0, 12001)
    rng = np.random.default_rng(1)
    y = np.sin(t) + 0.1 * rng.standard_normal(t.size)
    y[5000] = 7.0
    y[8000] = -6.0
    tt, yy = style.decimate(t, y, 1400)
    assert tt.size <= 1400
    assert yy.max() == 7.0 and yy.min() == -6.0
    assert np.all(np.diff(tt) >= 0.0)
    assert tt[0] == 0.0 and tt[-1] == 120.0
    cols = np.column_stack([y, -y])
    tt2, yy2 = style.decimate(t, cols, 1400)
    assert tt2.shape == yy2.shape and yy2[:, 1].max() == 6.0
    short_t, short_y = style.decimate(t[:100], cols[:100])
    assert short_t.shape == (100, 2) and np.array_equal(short_y, cols[:100])


def test_comparison_figure_overlays_runs(ds):
    other = ds.copy()
    other.attrs = dict(ds.attrs, controller="smc_known", scenario_name="other")
    fig = compare.comparison_figure({"NSMC": ds, "SMC known": other}, "position_error",
                                    title="test")
    labels = [t.get_text() for lg in fig.legends for t in lg.get_texts()]
    assert labels[:2] == ["NSMC", "SMC known"]          # runs by colour
    assert labels[2:] == ["quad 1 (leader)", "quad 2", "quad 3"]   # quads by line style
    assert len(fig.get_axes()) == 3
    assert fig.get_axes()[0].get_ylabel() == "x error [m]"
    assert set(compare.comparison_names({"a": ds})) == {*compare.COMPARISONS, compare.CARRYING}


def test_diverged_run_is_drawn(ds):
    bad = ds.isel(time=slice(0, 40)).copy()
    bad.attrs = dict(ds.attrs, status="diverged", status_time_s=0.39,
                     status_message="diverged: attitude beyond 1.5 rad: quad 2, state phi, "
                                    "at t = 0.3900 s")
    fig = run_figures.position_errors(bad)
    assert any("diverged" in t.get_text() for t in fig.texts)


@pytest.mark.slow   # redraws every figure of a run
def test_plot_command_redraws_every_figure(result_nc, ds, tmp_path, capsys):
    code = cli.main(["plot", str(result_nc), "--out", str(tmp_path / "figs")])
    out = capsys.readouterr().out
    assert code == 0
    for name in run_figures.run_figure_names(ds):
        png = tmp_path / "figs" / f"cable-nsmc_{name}.png"
        pdf = tmp_path / "figs" / f"cable-nsmc_{name}.pdf"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert pdf.read_bytes()[:5] == b"%PDF-"
        assert b"<svg" in png.with_suffix(".svg").read_bytes()[:400]
        assert str(png) in out
    assert not list((tmp_path / "figs").glob(".*"))        # no temporary files left


@pytest.mark.slow   # draws every figure of a run folder
def test_plot_takes_a_run_folder_as_animate_and_view_do(result_nc, tmp_path, capsys):
    code = cli.main(["plot", str(result_nc.parent), "--out", str(tmp_path / "figs"),
                     "--formats", "png"])
    assert code == 0, capsys.readouterr().err
    assert list((tmp_path / "figs").glob("cable-nsmc_*.png"))
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli.main(["plot", str(empty), "--out", str(tmp_path / "x")]) == 2
    assert "not a run folder" in capsys.readouterr().err


def test_plot_refuses_bad_input(tmp_path, capsys):
    assert cli.main(["plot", str(tmp_path / "missing.nc"), "--out", str(tmp_path)]) == 2
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    assert cli.main(["plot", str(junk), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("quadpayload: error:") == 2


# --- export ------------------------------------------------------------------------------------

def test_export_mat_round_trip(result_nc, ds, tmp_path, capsys):
    target = tmp_path / "run.mat"
    assert cli.main(["export", str(result_nc), "--format", "mat", "--out", str(target)]) == 0
    assert str(target) in capsys.readouterr().out
    mat = scipy.io.loadmat(target)
    assert np.allclose(np.ravel(mat["time"]), ds["time"].values)
    for name, var in ds.data_vars.items():
        arr = np.asarray(mat[name])
        assert arr.size == var.size, name
        assert np.array_equal(arr.reshape(var.shape), var.values.astype(float)), name
    cells = scipy.io.loadmat(target, simplify_cells=True)
    assert cells["dims"]["position"] == "time,quad,axis"
    assert cells["units"]["tension"] == "N"
    assert cells["attrs"]["scenario_name"] == "cable-nsmc"
    assert "controller:" in cells["attrs"]["scenario"]
    assert list(cells["axis"]) == ["x", "y", "z"]


def test_export_csv_round_trip(result_nc, ds, tmp_path, capsys):
    folder = tmp_path / "csv"
    assert cli.main(["export", str(result_nc), "--format", "csv", "--out", str(folder)]) == 0
    t, cols, vals = read_csv_variable(folder, "position")
    assert cols[:4] == ["q1_x", "q1_y", "q1_z", "q2_x"] and len(cols) == 9
    assert np.allclose(t, ds["time"].values, rtol=1e-9, atol=0)
    assert np.allclose(vals.reshape(ds["position"].shape), ds["position"].values, rtol=1e-9,
                       atol=1e-12)
    _, cols, vals = read_csv_variable(folder, "tension")
    assert cols == ["q1", "q2", "q3"]
    assert np.allclose(vals, ds["tension"].values, rtol=1e-9, atol=1e-12)
    _, cols, _ = read_csv_variable(folder, "payload_position")
    assert cols == ["x", "y", "z"]
    _, cols, _ = read_csv_variable(folder, "u")
    assert cols[:4] == ["q1_u1", "q1_u2", "q1_u3", "q1_u4"]
    with (folder / "variables.csv").open() as fh:
        listed = {row["file"] for row in csv.DictReader(fh)}
    assert listed == {f"{name}.csv" for name in ds.data_vars}
    assert (folder / "scenario.yaml").read_text() == ds.attrs["scenario"]


def test_export_default_paths(result_nc, tmp_path):
    assert default_output(result_nc, "mat") == result_nc.with_suffix(".mat")
    assert default_output(result_nc, "csv") == result_nc.parent / "result_csv"
    nc = tmp_path / "result.nc"
    nc.write_bytes(result_nc.read_bytes())
    assert cli.main(["export", str(nc), "--format", "mat"]) == 0
    assert xr.load_dataset(nc).sizes == load_result(result_nc).sizes
    assert (tmp_path / "result.mat").is_file()
