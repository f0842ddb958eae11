"""result.nc and metrics.json: written with netCDF4 directly from the run's arrays, read back by
xarray as exactly the run's dataset."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from quadpayload import load_result, load_scenario, simulate
from quadpayload.sim.metrics import compute_metrics
from quadpayload.sim.results import control_block
from quadpayload.sim.store import metrics_text


@pytest.mark.parametrize("sid", ["cable-nsmc", "paper-smc-unknown"])
def test_saved_result_reads_back_as_the_dataset(sid, tmp_path):
    r = simulate(load_scenario(sid, {"sim.t_final": 0.5}))
    nc, mj = r.save(tmp_path)
    ds = r.to_dataset()
    xr.testing.assert_identical(load_result(nc), ds)
    # metrics.json: the metrics of the run's full-precision arrays, which the file holds (the
    # states, references and inputs); the float32 tension gives the largest tension to 1e-7
    commanded, demand, f_max = r.rotor_demand()
    assert commanded.tobytes() == ds["u"].values.tobytes()
    payload = "payload_position" in ds
    of_dataset = compute_metrics(
        ds["time"].values, ds["position"].values,
        ds["position_d"].values - ds["position"].values, ds["u"].values,
        payload_position=ds["payload_position"].values if payload else None,
        payload_position_d=ds["payload_position_d"].values if payload else None,
        tension=ds["tension"].values.astype(float) if "tension" in ds else None,
        commanded=ds["u"].values, rotor_demand=demand, f_max=f_max,
        actuators=r.scenario.actuators.model, safety=4 * r.scenario.quadrotor.arm_length,
        status=ds.attrs["status"], message=ds.attrs["status_message"])
    stored, metrics = json.loads(mj.read_text()), r.metrics()
    # the control block comes from the scenario, which the file holds, not from its arrays
    assert stored.pop("control") == metrics.pop("control") == control_block(r.scenario.sim)
    if payload:
        largest = of_dataset.pop("max_tension_n")
        assert stored.pop("max_tension_n") == metrics.pop("max_tension_n")
        assert largest == pytest.approx(r.logged("tension").max(), rel=1e-7)
    assert stored == json.loads(json.dumps(of_dataset))
    assert metrics == of_dataset


def test_the_logs_are_stored_compressed_the_states_without_loss(tmp_path):
    """Every logged array is zlib-compressed on shuffled bytes and chunked along time; the
    states, inputs and references read back bit for bit as float64, the diagnostics as float32
    and say so."""
    import netCDF4

    from quadpayload.sim.results import FULL_PRECISION

    r = simulate(load_scenario("cable-nsmc", {"sim.t_final": 0.5}))
    nc_path, _ = r.save(tmp_path)
    with netCDF4.Dataset(nc_path) as nc:
        for name in ("position", "u", "tension", "payload_position"):
            var = nc.variables[name]
            assert var.filters()["zlib"] and var.filters()["shuffle"], name
            assert var.chunking()[0] == min(var.shape[0], 4096), name
    back = load_result(nc_path)
    states = r.quad_states
    exact = {"position": states[:, :, 0:3], "attitude": states[:, :, 3:6],
             "velocity": states[:, :, 6:9], "angular_rate": states[:, :, 9:12],
             "payload_position": r.payload_states[:, 0:3],
             "payload_velocity": r.payload_states[:, 3:6], "u": r.logged("u")}
    for name, values in exact.items():
        assert back[name].dtype == np.float64 and name in FULL_PRECISION, name
        assert back[name].values.tobytes() == np.ascontiguousarray(values).tobytes(), name
    for name in ("tension", "s", "f_true", "lyapunov", "theta_hat_norm", "position_error"):
        assert back[name].dtype == np.float32, name
        assert "float32" in back[name].attrs["precision"], name
    logged = r.logged("tension").astype(np.float32)
    assert back["tension"].values.tobytes() == logged.tobytes()


def test_logged_names_the_declared_diagnostics():
    r = simulate(load_scenario("cable-smc-known", {"sim.t_final": 0.2}))
    names = [d.name for d, _ in r.columns]
    assert names[0] == "u" and "tension" in names and "s" in names
    assert r.logged("tension").shape == (r.time.size, 3)
    assert r.logged("s").shape == (r.time.size, 3, 4)
    np.testing.assert_array_equal(r.logged("u"), r.to_dataset()["u"].values)
    with pytest.raises(KeyError, match="not logged"):
        r.logged("theta_dot")


def test_metrics_json_holds_the_mapping_with_one_line_per_quad():
    quad = {"quad": 1, "steady_error_m": {"x": 0.1, "y": -2e-17, "z": float("inf")}}
    tricky = 'a message that spells\n  "quads": [] inside a string'
    m = {"status": "completed", "message": tricky, "quads": [quad, {**quad, "quad": 2}],
         "min_quad_distance_m": 3.0}
    text = metrics_text(m)
    assert json.loads(text) == m and text.endswith("}\n")
    lines = text.splitlines()
    start = lines.index('  "quads": [')
    assert [json.loads(line.strip().rstrip(",")) for line in lines[start + 1:start + 3]] == \
        m["quads"]
    assert lines[start + 3] == "  ],"
    # no quads (a lone sample): the plain indented mapping
    lone = {"status": "diverged", "message": "diverged", "quads": []}
    assert metrics_text(lone) == json.dumps(lone, indent=2) + "\n"
