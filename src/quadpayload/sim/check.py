"""Conformance checks for stage parts, in the spirit of Gymnasium's ``check_env``.

:func:`check_controller`, :func:`check_plant` and :func:`check_actuators` take a registered
kind and verify what the engine relies on: the bundles the part builds, the sizes of its
states, finite outputs of its compiled functions on a sampled set of states, determinism, that a
batch run equals a single run bit for bit, and that every diagnostic it declares is logged.
:func:`check_trajectory` verifies a leader trajectory's row and its analytic derivatives. Each
raises :class:`ConformanceError` naming the first check that failed and returns the names of the
checks that passed. The test suite runs them over every registered part.
"""

from __future__ import annotations

import numpy as np

from quadpayload.config.parts import ControllerSection
from quadpayload.core import layout as L
from quadpayload.core import stages
from quadpayload.sim.assemble import assemble


class ConformanceError(AssertionError):
    """A part breaks the stage contract (the message says which check and how)."""


def _scenario(controller: str, plant: str, t_final: float = 0.2, actuators: str = "ideal",
              overrides: dict | None = None):
    from quadpayload.config.scenario import load_scenario

    return load_scenario("paper-smc-known", {"controller.kind": controller, "plant.model": plant,
                                             "actuators.model": actuators,
                                             "sim.t_final": t_final, "sim.log_interval": 0.01,
                                             "initial.quad_positions": None,
                                             **(overrides or {})})


def _sampled_states(a, rng, count: int) -> list[np.ndarray]:
    """States around the initial one: quads displaced by up to 1 m, tilted by up to 0.3 rad,
    moving at up to 1 m/s and 0.5 rad/s; further states as initialised."""
    out = []
    for _ in range(count):
        y = a.y0.copy()
        for i in range(a.n):
            b = L.NX * i
            y[b:b + 3] += rng.uniform(-1.0, 1.0, 3) + np.array([0.0, 0.0, 4.0])
            y[b + L.PHI:b + L.PSI + 1] += rng.uniform(-0.3, 0.3, 3)
            y[b + L.XD:b + L.ZD + 1] = rng.uniform(-1.0, 1.0, 3)
            y[b + L.PHID:b + L.PSID + 1] = rng.uniform(-0.5, 0.5, 3)
        out.append(y)
    return out


def _require(ok: bool, check: str, what: str) -> None:
    if not ok:
        raise ConformanceError(f"{check}: {what}")


def _check_run(scenario, passed: list[str], declared: tuple[stages.Diagnostic, ...],
               label: str) -> None:
    from quadpayload.sim.batch import simulate_batch
    from quadpayload.sim.simulation import simulate

    single = simulate(scenario)
    _require(single.completed, f"{label} short run", single.message)
    _require(np.isfinite(single.states).all() and np.isfinite(single.diag).all(),
             f"{label} short run", "non-finite logs")
    names = [d.name for d, _ in single.columns]
    for d in declared:
        _require(d.name in names, f"{label} diagnostics", f"{d.name!r} declared, not logged")
        try:
            values = single.logged(d.name)
        except KeyError as exc:
            raise ConformanceError(f"{label} diagnostics: {exc}") from None
        _require(values.shape[:2] == (single.time.size, scenario.formation.n)
                 and (d.dim is None or values.shape[2] == d.width),
                 f"{label} diagnostics", f"{d.name!r} has shape {values.shape}")
    ds = single.to_dataset()
    _require(all(d.name in ds for d in declared), f"{label} dataset",
             "a declared diagnostic is missing from the dataset")
    passed.append(f"{label}: short run completes, declared diagnostics logged")
    again = simulate(scenario)
    _require(np.array_equal(single.diag, again.diag) and np.array_equal(single.states,
                                                                        again.states),
             f"{label} determinism", "two runs of the same scenario differ")
    passed.append(f"{label}: deterministic")
    batched = simulate_batch([scenario, scenario], threads=2)
    for b in batched:
        _require(np.array_equal(b.states, single.states) and np.array_equal(b.diag, single.diag)
                 and np.array_equal(b.theta_final, single.theta_final)
                 and b.status == single.status,
                 f"{label} batch", "a batch run differs from simulate()")
    passed.append(f"{label}: batch == simulate, bit for bit")


def _check_bundles(part: stages.Part, scenario, label: str, passed: list[str]):
    a = assemble(scenario)
    params = getattr(a.loop, part.stage)
    _require(type(params) is part.params_type, f"{label} params",
             f"params() returned {type(params).__name__}, not the part's params_type "
             f"{part.params_type.__name__}")
    work = getattr(a.make_work(), part.stage)
    _require(isinstance(work, tuple), f"{label} work", "work() must return a (named) tuple")
    ny = a.n_plant + a.n_z + a.n_act
    _require(a.y0.shape == (ny,) and np.isfinite(a.y0).all(),
             f"{label} states", f"initial state of shape {a.y0.shape}, expected ({ny},) and "
                                f"finite")
    passed.append(f"{label}: bundles and state sizes")
    return a


def _one_step(a, y):
    """One RK4 step of 1 ms from ``y`` through the run's own compiled integrator, logged at
    both ends: (logged rows, new state)."""
    from quadpayload.sim.simulation import Rk4Run

    sim = a.scenario.sim.model_copy(update={"t_final": 1e-3, "dt": 1e-3, "log_interval": 1e-3})
    run = Rk4Run(a.scenario.model_copy(update={"sim": sim}), a)
    run.y[:] = y
    run.advance(1)
    return run.logs[2], run.y


def _check_rhs(a, rng, label: str, passed: list[str]) -> None:
    """Inputs, diagnostics and one step from each of 8 sampled states."""
    for y in _sampled_states(a, rng, 8):
        (rows, y1), (rows2, y2) = (_one_step(a, y) for _ in range(2))
        _require(np.isfinite(rows).all() and np.isfinite(y1).all(), f"{label} outputs",
                 "non-finite inputs, diagnostics or next state from a sampled state")
        _require(np.array_equal(rows, rows2) and np.array_equal(y1, y2), f"{label} determinism",
                 "one step from the same state differs between two calls")
    passed.append(f"{label}: finite, deterministic step and diagnostics on 8 sampled states")


def check_controller(kind: str, *, plants: tuple[str, ...] | None = None,
                     seed: int = 0, overrides: dict | None = None) -> list[str]:
    """Check the registered controller ``kind`` on every registered plant it accepts (or on
    ``plants``), configured with the dotted-key ``overrides`` (its options). Returns the checks
    passed; raises :class:`ConformanceError`."""
    part = stages.get("controller", kind)
    _require(isinstance(part.section, type) and issubclass(part.section, ControllerSection),
             f"controller {kind}", "its section must subclass config.ControllerSection")
    rng = np.random.default_rng(seed)
    passed: list[str] = []
    tried = 0
    for plant_kind in plants or stages.kinds("plant"):
        plant = stages.get("plant", plant_kind)
        try:
            part.check_plant(plant)
        except ValueError:
            continue
        tried += 1
        label = f"controller {kind} on plant {plant_kind}"
        scenario = _scenario(kind, plant_kind, overrides=overrides)
        a = _check_bundles(part, scenario, label, passed)
        _check_rhs(a, rng, label, passed)
        _check_run(scenario, passed, part.diagnostics, label)
    _require(tried > 0, f"controller {kind}", "accepts none of the registered plants")
    return passed


def check_plant(kind: str, *, controller: str = "none", seed: int = 0) -> list[str]:
    """Check the registered plant ``kind`` in closed loop with ``controller`` (default: none,
    every input zero). Returns the checks passed; raises :class:`ConformanceError`."""
    part = stages.get("plant", kind)
    rng = np.random.default_rng(seed)
    passed: list[str] = []
    label = f"plant {kind}"
    scenario = _scenario(controller, kind)
    a = _check_bundles(part, scenario, label, passed)
    params = a.loop.plant
    _require(all(hasattr(params, f) for f in ("n", "quad", "has_payload")), f"{label} params",
             "a plant's params need the fields n, quad and has_payload")
    work = a.make_work().plant
    _require(all(hasattr(work, f) for f in ("trig", "fext")), f"{label} work",
             "a plant's work needs the fields trig and fext")
    _require(bool(params.has_payload) == part.has_payload, f"{label} params",
             "params.has_payload disagrees with the part's has_payload")
    _check_rhs(a, rng, label, passed)
    _check_run(scenario, passed, part.diagnostics, label)
    return passed


def check_actuators(kind: str, *, controller: str = "smc_known", seed: int = 0) -> list[str]:
    """Check the registered actuators part ``kind`` on every registered plant, in closed loop
    with ``controller``: its bundles and states, finite deterministic steps, a short run with
    its diagnostics logged, batch == simulate. Returns the checks passed; raises
    :class:`ConformanceError`."""
    part = stages.get("actuators", kind)
    rng = np.random.default_rng(seed)
    passed: list[str] = []
    for plant_kind in stages.kinds("plant"):
        label = f"actuators {kind} on plant {plant_kind}"
        scenario = _scenario(controller, plant_kind, actuators=kind)
        a = _check_bundles(part, scenario, label, passed)
        _require(a.n_act == part.n_states(scenario), f"{label} states",
                 f"{a.n_act} actuator states in the loop, the part declares "
                 f"{part.n_states(scenario)}")
        _require(not part.passthrough or (a.n_act == 0 and not part.diagnostics),
                 f"{label} states", "a pass-through part has neither states nor diagnostics")
        _check_rhs(a, rng, label, passed)
        _check_run(scenario, passed, part.diagnostics, label)
    return passed


# the times a trajectory is checked at: over 30 s, none on a round number (a waypoint's time)
_TRAJECTORY_TIMES = 0.0137 + 0.7731 * np.arange(40)
_STEP = 1e-5  # s, of the central differences
_DERIVATIVES = (("velocity", L.R_POS, L.R_VEL, 3), ("acceleration", L.R_VEL, L.R_ACC, 3),
                ("yaw rate", L.R_PSI, L.R_PSID, 1), ("yaw acceleration", L.R_PSID, L.R_PSIDD, 1))


def check_trajectory(kind: str, *, leader: dict | None = None) -> list[str]:
    """Check the registered leader trajectory ``kind`` (core/trajectories) with the keys
    ``leader`` (default: its section's defaults): its section and bundle, that its kernel writes
    every entry of the row, finite and deterministic, and that its velocity, acceleration, yaw
    rate and yaw acceleration are the derivatives of its position, velocity, yaw and yaw rate
    (central differences at 40 times over 30 s, to 1e-6 relative). Returns the checks passed;
    raises :class:`ConformanceError`."""
    from quadpayload.config.leader import LeaderSection
    from quadpayload.config.scenario import load_scenario
    from quadpayload.core.trajectories import base

    trajectory = base.get(kind)
    label = f"trajectory {kind}"
    _require(isinstance(trajectory.section, type)
             and issubclass(trajectory.section, LeaderSection), f"{label} section",
             "its section must subclass config.leader.LeaderSection")
    s = load_scenario("paper-smc-known", {"leader": {**(leader or {}), "kind": kind}})
    p = base.trajectory_params(s)
    _require(type(p) is trajectory.params_type, f"{label} params",
             f"params() built a {type(p).__name__}; its params_type is "
             f"{trajectory.params_type.__name__}")
    passed = [f"{label}: section and bundle"]

    def rows(times: np.ndarray) -> np.ndarray:
        out = np.full((times.size, L.NREF), np.nan)  # an entry left unwritten stays NaN
        for k, t in enumerate(times):
            base.leader_state(p, float(t), out[k])
        return out

    at = rows(_TRAJECTORY_TIMES)
    _require(np.isfinite(at).all(), f"{label} row",
             "the kernel leaves an entry of the row unwritten or writes a non-finite one")
    _require(np.array_equal(at, rows(_TRAJECTORY_TIMES)), f"{label} determinism",
             "two calls at the same time differ")
    passed.append(f"{label}: every entry written, finite, deterministic")
    slope = (rows(_TRAJECTORY_TIMES + _STEP) - rows(_TRAJECTORY_TIMES - _STEP)) / (2 * _STEP)
    for name, value, rate, width in _DERIVATIVES:
        fd, analytic = slope[:, value:value + width], at[:, rate:rate + width]
        bad = np.argwhere(np.abs(fd - analytic) > 1e-6 * (1.0 + np.abs(analytic)))
        if bad.size:
            k, a = bad[0]
            _require(False, f"{label} {name}",
                     f"at t = {_TRAJECTORY_TIMES[k]:.4g} s it is {analytic[k, a]:.9g}; central "
                     f"differences give {fd[k, a]:.9g}")
    passed.append(f"{label}: velocity, acceleration and yaw rates equal central differences")
    return passed
