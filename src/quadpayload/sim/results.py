"""One result object per run and its variables as an ``xarray.Dataset`` (written by
:mod:`quadpayload.sim.store`)."""

from __future__ import annotations

import json
from collections import namedtuple
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadpayload.config.faults import fault_records
from quadpayload.config.schema import Scenario
from quadpayload.core import layout as L
from quadpayload.sim.metrics import compute_metrics
from quadpayload.sim.store import (
    metrics_text,
    package_version,
    write_netcdf,
    write_run_folder,
)

_Ratio = namedtuple("_Ratio", "b_over_d")   # what eq. 2's inverse reads of the frame


# the payload's states (layout.py): a point mass's six, then a rigid body's quaternion and rates
PAYLOAD_STATE_NAMES = ("x", "y", "z", "xdot", "ydot", "zdot", "q_w", "q_x", "q_y", "q_z",
                       "omega_x", "omega_y", "omega_z")


@dataclass
class RunStatus:
    code: int = L.ST_COMPLETED
    quad: int = -1          # 0-based; -1 for the payload / controller / actuator states / none
    state: int = -1
    time: float = float("nan")

    @property
    def completed(self) -> bool:
        return self.code == L.ST_COMPLETED

    def message(self, has_payload: bool, n_z: int = -1, n_pay: int = L.NPAY) -> str:
        """One line: what diverged, where (quad, state), when; ``n_z`` (the controller's
        states; -1: unknown) tells the actuators' states, which follow, from the controller's;
        ``n_pay``: the payload's states (a rigid payload's are 13)."""
        if self.completed:
            return "completed"
        what = L.STATUS_NAMES[self.code]
        if self.code == L.ST_OVERFLOW:
            where = f"quad {self.quad + 1}"
        elif self.quad >= 0:
            where = f"quad {self.quad + 1}, state {L.STATE_NAMES[self.state]}"
        elif self.code == L.ST_POSITION:
            where = f"payload, state {'xyz'[self.state]}"
        elif has_payload and 0 <= self.state < n_pay:
            where = f"payload, state {PAYLOAD_STATE_NAMES[self.state]}"
        else:
            k = self.state - (n_pay if has_payload else 0)
            where = (f"actuator state {k - n_z}" if 0 <= n_z <= k
                     else f"controller state {k}")
        return f"{what}: {where}, at t = {self.time:.4f} s"


@dataclass
class Result:
    """What one simulation returns. Arrays stop at the last finite logged sample."""

    scenario: Scenario
    time: np.ndarray            # (T,) s
    states: np.ndarray          # (T, n_plant) plant states (layout.py), no controller states
    diag: np.ndarray            # (T, N, d_width) per-quad rows: u, reference, diagnostics
    status: RunStatus
    wall_time_s: float
    theta_final: np.ndarray = field(default_factory=lambda: np.zeros(0))  # controller states
    columns: list = field(default_factory=list)   # (Diagnostic, first column) of a diag row
    # the parts' quantities computed after the run (Part.series): name -> (dims, values,
    # attrs), dataset variables as they are
    series: dict = field(default_factory=dict)

    def __post_init__(self):
        # the integrator guards the states; a logged quantity can still overflow on finite
        # states (s^2 of an absurd error): the logs stop before it, and the run says so
        bad = ~np.isfinite(self.diag).reshape(self.diag.shape[0], -1).all(axis=1)
        if bad.any():
            k = int(np.argmax(bad))
            quad = int(np.argmax(~np.isfinite(self.diag[k]).all(axis=1)))
            self.status = RunStatus(L.ST_OVERFLOW, quad, -1, float(self.time[k]))
            self.time, self.states, self.diag = self.time[:k], self.states[:k], self.diag[:k]
            self.series = {name: (dims, values[:k], attrs)
                           for name, (dims, values, attrs) in self.series.items()}

    @property
    def completed(self) -> bool:
        return self.status.completed

    @property
    def has_payload(self) -> bool:
        return self.states.shape[1] > L.NX * self.scenario.formation.n

    @property
    def message(self) -> str:
        return self.status.message(self.has_payload, self.theta_final.size,
                                   self.states.shape[1] - L.NX * self.scenario.formation.n)

    def logged(self, name: str) -> np.ndarray:
        """The logged per-quad quantity ``name`` (T, N) or (T, N, width), e.g. ``"u"``,
        ``"s"``, ``"tension"``; KeyError if this run's parts do not log it."""
        for d, col in self.columns:
            if d.name == name:
                if col + d.width > self.diag.shape[2]:
                    raise KeyError(f"{name!r} is declared beyond the logged row")
                block = self.diag[:, :, col:col + d.width]
                return block[:, :, 0] if d.dim is None else block
        raise KeyError(f"{name!r} is not logged by this run (logged: "
                       f"{', '.join(d.name for d, _ in self.columns)})")

    @property
    def reference(self) -> np.ndarray:
        """(T, N, NREF) desired states (layout R_*)."""
        from quadpayload.sim.assemble import D_REF

        return self.diag[:, :, D_REF:D_REF + L.NREF]

    @property
    def quad_states(self) -> np.ndarray:
        """(T, N, NX) each quad's plant states (layout.py: position [m], Euler angles [rad],
        velocity [m/s], Euler rates [rad/s])."""
        n = self.scenario.formation.n
        return self.states[:, : L.NX * n].reshape(self.time.size, n, L.NX)

    @property
    def position_error(self) -> np.ndarray:
        """(T, N, 3) desired - actual position of each quad [m]."""
        return self.reference[:, :, L.R_POS:L.R_POS + 3] - self.quad_states[:, :, 0:3]

    @property
    def payload_states(self) -> np.ndarray | None:
        """(T, NPAY) payload position [m] and velocity [m/s]; None for a run without one."""
        if not self.has_payload:
            return None
        off = L.NX * self.scenario.formation.n
        return self.states[:, off:off + L.NPAY]

    @property
    def payload_attitude(self) -> np.ndarray | None:
        """(T, 4) the rigid payload's unit quaternion (w, x, y, z), body to world; None for a
        run without a rigid payload (layout ``P_QUAT``)."""
        off = L.NX * self.scenario.formation.n
        if self.states.shape[1] < off + L.NPAY_RIGID:
            return None
        return self.states[:, off + L.P_QUAT:off + L.P_QUAT + 4]

    @property
    def payload_position_d(self) -> np.ndarray:
        """(T, 3) desired payload position [m]: the formation's, with the smooth start from the
        payload's initial position (:func:`quadpayload.core.reference.payload_references`)."""
        from quadpayload.core.reference import payload_references

        payload = self.payload_states
        start = None if payload is None or self.time.size == 0 else payload[0, 0:3]
        return payload_references(self.scenario, self.time, start)[:, L.R_POS:L.R_POS + 3]

    @property
    def status_word(self) -> str:
        """``completed`` or ``diverged`` (metrics.json and the dataset's ``status``)."""
        return "completed" if self.completed else "diverged"

    def to_dataset(self):
        """The run as an ``xarray.Dataset`` (variables, coordinates, units, metadata)."""
        return to_dataset(self)

    def metrics(self) -> dict:
        """The run's ``metrics.json`` mapping (:func:`quadpayload.sim.metrics.compute_metrics`
        on its arrays)."""
        from quadpayload.sim.metrics import safety_distance

        payload = self.payload_states
        logged = {d.name for d, _ in self.columns}
        rotors = {"rotor_force", "rotor_saturated"} <= logged
        commanded, demand, f_max = self.rotor_demand()
        rotation, rotation_d = self.payload_rotations()
        metrics = compute_metrics(
            self.time, self.quad_states[:, :, 0:3], self.position_error, self.logged("u"),
            payload_position=None if payload is None else payload[:, 0:3],
            payload_position_d=None if payload is None else self.payload_position_d,
            tension=self.logged("tension") if "tension" in logged else None,
            rotor_force=self.logged("rotor_force") if rotors else None,
            rotor_saturated=self.logged("rotor_saturated") if rotors else None,
            commanded=commanded, rotor_demand=demand, f_max=f_max,
            actuators=self.scenario.actuators.model,
            payload_rotation=rotation, payload_rotation_d=rotation_d,
            safety=safety_distance(self.scenario.quadrotor.arm_length),
            status=self.status_word, message=self.message)
        metrics["control"] = control_block(self.scenario.sim)
        if self.scenario.faults:
            metrics["faults"] = self.faults
        return metrics

    def payload_rotations(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """A rigid payload's attitudes R (T, 3, 3) and its design attitude R_d (3, 3)
        (plants/rigid.py); (None, None) without one."""
        if self.payload_attitude is None:
            return None, None
        from quadpayload.core.plants.rigid import design_attitude, rotations

        return (rotations(self.payload_attitude),
                rotations(design_attitude(self.scenario))[0])

    def rotor_demand(self) -> tuple[np.ndarray, np.ndarray, float]:
        """What the controller asked for: its inputs (T, N, 4) (``u_cmd`` where the actuators
        log it, else ``u``), with :func:`rotor_demand`'s rotor forces and limit."""
        logged = {d.name for d, _ in self.columns}
        commanded = self.logged("u_cmd" if "u_cmd" in logged else "u")
        return (commanded, *rotor_demand(self.scenario, commanded))

    @property
    def faults(self) -> list[dict]:
        """The scenario's faults, each with whether it fired before the run ended."""
        t_end = float(self.time[-1]) if self.time.size else 0.0
        return fault_records(self.scenario.faults, t_end)

    def save(self, out_dir: str | Path, metrics: dict | None = None) -> tuple[Path, Path]:
        """Write ``result.nc`` (NetCDF4, the variables of :meth:`to_dataset`) and
        ``metrics.json`` (``metrics``, by default :meth:`metrics`; see :func:`metrics_text`)
        into ``out_dir`` as one unit: see :func:`write_run_folder`. Written with netCDF4
        directly: the xarray stack (with pandas and dask) costs more than a short run."""
        data, coords, attrs = dataset_content(self)
        text = metrics_text(self.metrics() if metrics is None else metrics)
        return write_run_folder(Path(out_dir), lambda p: write_netcdf(p, data, coords, attrs),
                                text)


def control_block(sim) -> dict:
    """The ``control`` block of metrics.json: how the controller ran (``sim.control``), at
    which rate and with which delay (``sim.control_delay``, in s and in control periods)."""
    sampled = sim.control == "sampled"
    return {"mode": sim.control, "rate_hz": float(sim.control_rate) if sampled else None,
            "delay_s": float(sim.control_delay), "delay_periods": sim.delay_samples}


def rotor_demand(scenario: Scenario, commanded: np.ndarray) -> tuple[np.ndarray, float]:
    """The rotor forces (T, N, 4) [N] that eq. 2 needs for the inputs ``commanded`` (T, N, 4)
    (:func:`~quadpayload.core.plants.quadrotor.rotor_forces`) and one rotor's limit f_max [N]
    of the frame (:func:`~quadpayload.core.actuators.rotors.force_limit`, which with ideal
    actuators is the limit rotors of ``actuators.thrust_to_weight`` would have)."""
    from quadpayload.core.actuators.rotors import force_limit
    from quadpayload.core.plants.quadrotor import rotor_forces

    q = scenario.quadrotor
    ratio = _Ratio(b_over_d=float(q.lift_coefficient / q.moment_factor))
    demand = np.stack(rotor_forces.py_func(np.moveaxis(commanded, 2, 0), ratio), axis=2)
    return demand, force_limit(scenario)


def to_dataset(r: Result):
    """The ``xarray.Dataset`` of a run (see :func:`dataset_content`)."""
    import xarray as xr

    data, coords, attrs = dataset_content(r)
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)


# the variables kept in float64: the plant's states, the applied inputs, the references and
# what the sensors gave the controller (truth + noise, compared with the states to the last
# bit), from which a run's trajectory and its errors are recomputed exactly; every other float
# variable (the errors as logged, the controller's and the parts' diagnostics) is kept in
# float32, 7 significant digits, which halves the file
FULL_PRECISION = frozenset({
    "position", "velocity", "attitude", "angular_rate", "payload_position", "payload_velocity",
    "payload_attitude", "payload_angular_velocity", "rotor_force", "u", "position_d",
    "velocity_d", "attitude_d", "payload_position_d",
    *(f"{kind}_{group}" for kind in ("measured", "sensor_bias")
      for group in ("position", "velocity", "attitude", "rates")),
    "measured_neighbour_offset"})
DIAGNOSTIC_NOTE = "stored as float32 (a diagnostic; docs/conventions.md)"


def _stored(data: dict) -> dict:
    """``data`` with every float variable outside :data:`FULL_PRECISION` as float32, its
    ``precision`` attribute saying so."""
    out = {}
    for name, (dims, values, attrs) in data.items():
        values = np.asarray(values)
        if values.dtype == np.float64 and name not in FULL_PRECISION:
            values, attrs = values.astype(np.float32), {**attrs, "precision": DIAGNOSTIC_NOTE}
        out[name] = (dims, values, attrs)
    return out


def dataset_content(r: Result) -> tuple[dict, dict, dict]:
    """Variables (name -> (dims, values, attrs)), coordinates and metadata of a run; the
    diagnostics in float32 (:data:`FULL_PRECISION`)."""
    from quadpayload.config.scenario import scenario_yaml

    n = r.scenario.formation.n
    T = r.time.size
    q = r.quad_states
    ref = r.reference
    pos_d = ref[:, :, L.R_POS:L.R_POS + 3]
    vel_d = ref[:, :, L.R_VEL:L.R_VEL + 3]
    att_d = np.zeros((T, n, 3))
    att_d[:, :, 2] = ref[:, :, L.R_PSI]
    tqa = ("time", "quad", "axis")
    tqg = ("time", "quad", "angle")
    data = {
        "position": (tqa, q[:, :, 0:3], {"units": "m", "long_name": "quad position, world"}),
        "velocity": (tqa, q[:, :, 6:9], {"units": "m/s"}),
        "attitude": (tqg, q[:, :, 3:6], {"units": "rad", "long_name": "ZYX Euler angles"}),
        "angular_rate": (tqg, q[:, :, 9:12], {"units": "rad/s", "long_name": "Euler rates"}),
        "position_d": (tqa, pos_d, {"units": "m", "long_name": "desired position (eqs. 3-7)"}),
        "velocity_d": (tqa, vel_d, {"units": "m/s"}),
        "attitude_d": (tqg, att_d, {"units": "rad"}),
        "position_error": (tqa, r.position_error,
                           {"units": "m", "long_name": "desired - actual"}),
        "attitude_error": (tqg, att_d - q[:, :, 3:6], {"units": "rad"}),
    }
    coords = {"time": ("time", r.time, {"units": "s"}), "quad": np.arange(1, n + 1),
              "axis": ["x", "y", "z"], "angle": ["phi", "theta", "psi"]}
    for d, _ in r.columns:
        attrs = {k: v for k, v in (("units", d.units), ("long_name", d.long_name)) if v}
        dims = ("time", "quad") if d.dim is None else ("time", "quad", d.dim)
        values = r.logged(d.name)
        data[d.name] = (dims, values.astype(np.int8) if d.flag else values, attrs)
        if d.dim is not None:
            coords.setdefault(d.dim, list(d.coords))
    payload = r.payload_states
    if payload is not None:
        data["payload_position"] = (("time", "axis"), payload[:, 0:3], {"units": "m"})
        data["payload_velocity"] = (("time", "axis"), payload[:, 3:6], {"units": "m/s"})
    attitude = r.payload_attitude
    if attitude is not None:
        off = L.NX * n
        data["payload_attitude"] = (
            ("time", "quaternion"), attitude,
            {"units": "1", "long_name": "payload attitude, unit quaternion body to world"})
        data["payload_angular_velocity"] = (
            ("time", "axis"), r.states[:, off + L.P_OMEGA:off + L.P_OMEGA + 3],
            {"units": "rad/s", "long_name": "payload angular velocity, body frame"})
        coords["quaternion"] = ["w", "x", "y", "z"]
    if "tension" in data:
        data["slack"] = (("time", "quad"), (r.logged("tension") <= 0.0).astype(np.int8),
                         {"long_name": "1 where the cable carries no tension"})
    s = r.scenario
    data["payload_position_d"] = (("time", "axis"), r.payload_position_d,
                                  {"units": "m", "long_name": "desired payload position"})
    data.update(r.series)
    attrs = {
        "title": f"quadpayload run: {s.name}",
        "scenario_name": s.name,
        "scenario": scenario_yaml(s),
        "seed": s.sim.seed,
        "package_version": package_version(),
        "plant": s.plant.model,
        "controller": s.controller.kind,
        "status": r.status_word,
        "status_code": r.status.code,
        "status_message": r.message,
        "status_time_s": r.status.time,
        "wall_time_s": r.wall_time_s,
        **({"faults": json.dumps(r.faults)} if s.faults else {}),
        "conventions": "world frame z up; error = desired - actual; SI units; quad 1 leads",
    }
    return _stored(data), coords, attrs
