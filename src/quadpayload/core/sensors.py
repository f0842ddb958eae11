"""The sensors stage: what the controller sees. ``ideal``: the true state, without a copy;
``noisy``: the true state plus held white noise and a constant bias per channel group, with an
optional first-order digital filter per group, the neighbours' relative positions with a noise
level of their own, and dropouts that hold a quad's last measurement (docs/sensors.md)."""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from quadpayload.config.sensing import GROUPS, UNITS, check_scenario, resolve, resolve_neighbours
from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.quadrotor import C_PHI, S_PHI, TRIG_WIDTH
from quadpayload.core.sensor_noise import (
    ROUND_UP,
    biases,
    neighbour_bytes,
    neighbour_scale,
    neighbour_table,
    noise_table,
    sample_index,
    sample_scale,
    table_bytes,
    trig_tables,
)
from quadpayload.core.stages import Diagnostic, Sensors, get, register

IdealSensorsParams = namedtuple("IdealSensorsParams", [])


class IdealSensors(Sensors):
    """The controller sees the plant's true state and its attitude trig."""

    kind = "ideal"
    label = "true state"
    params_type = IdealSensorsParams
    passthrough = True

    def params(self, scenario, context):
        return IdealSensorsParams()


IDEAL = register(IdealSensors())


# n: quads; position, velocity, attitude, rates: each group's held errors (rows, N, 3) [SI];
# attitude_cos, attitude_sin: cos and sin of the attitude errors; *_scale: a group's samples
# per second as the index multiplies them (0: one row for the run); bias: (4, N, 3),
# sigma: (4, 3), rate: (4,) [Hz], the groups in GROUPS order (for the series);
# filtered: any group is; filter_scale (4,): each group's samples per second for its filter's
# clock; filter_decay (4,): 1 / (rate tau) per group, 0 unfiltered (the filter keeps
# exp(-filter_decay) of its state per sample); drop_quad, drop_start, drop_end (M,): the
# sensor dropouts (0-based quad, [start, end) s); relative: the sensors measure the
# neighbours' offsets (neighbour_block); neighbour: their held errors (rows, N, 3),
# neighbour_scale; block: the first index of the offsets in meas (the plant's state count)
NoisySensorsParams = namedtuple("NoisySensorsParams", [
    "n", "position", "velocity", "attitude", "rates", "attitude_cos", "attitude_sin",
    "position_scale", "velocity_scale", "attitude_scale", "rates_scale", "bias", "sigma",
    "rate", "filtered", "filter_scale", "filter_decay", "drop_quad", "drop_start", "drop_end",
    "relative", "neighbour", "neighbour_scale", "block"])
# held, held_trig, held_offset: each quad's last measurement (state, trig, neighbour offset),
# what a dropout holds; filt: the filters' states (N, 12); filt_k (4,): the last sample each
# group's filter took (-1: none yet); dropped (N,): the quad's measurements are held now
NoisySensorsWork = namedtuple("NoisySensorsWork", [
    "held", "held_trig", "held_offset", "filt", "filt_k", "dropped"])

# first state of each group in a quad's 12 (layout.py), in GROUPS order
_GROUP_STATE = (L.X, L.XD, L.PHI, L.PHID)
_ATTITUDE = 2   # the attitude group's index in GROUPS


@kernel(inline="always")
def _add_held(y, table, k, offset, n, meas):
    for i in range(n):
        b = L.NX * i + offset
        row = table[k, i]
        for a in range(3):
            meas[b + a] = y[b + a] + row[a]


@kernel(inline="always")
def _rotate_trig(trig, cos_e, sin_e, k, n, meas_trig):
    # trig of the measured angles a + e from the true angles' (trig, the plant's of y) and
    # the held error's: cos(a + e) = cos a cos e - sin a sin e, sin(a + e) = sin a cos e +
    # cos a sin e; exact for e = 0 (cos e = 1, sin e = 0)
    for i in range(n):
        tr, out, ce, se = trig[i], meas_trig[i], cos_e[k, i], sin_e[k, i]
        for a in range(3):
            c, s = tr[C_PHI + a], tr[S_PHI + a]
            out[C_PHI + a] = c * ce[a] - s * se[a]
            out[S_PHI + a] = s * ce[a] + c * se[a]


@kernel(inline="always")
def _neighbour_offsets(p, t, y, n, meas):
    # quad i's measured mean offset of its neighbours, mean_j!=i (p_j - p_i) + held error:
    # (sum_j p_j - n p_i) / (n - 1) of the true positions
    k = sample_index(t, p.neighbour_scale, p.neighbour.shape[0])
    inv = 1.0 / (n - 1)
    for a in range(3):
        total = 0.0
        for i in range(n):
            total += y[L.NX * i + a]
        for i in range(n):
            meas[p.block + 3 * i + a] = ((total - n * y[L.NX * i + a]) * inv
                                         + p.neighbour[k, i, a])


@kernel(inline="always")
def _mark_dropped(p, t, work, n):
    for i in range(n):
        work.dropped[i] = False
    for m in range(p.drop_quad.shape[0]):
        if p.drop_start[m] <= t < p.drop_end[m]:
            work.dropped[p.drop_quad[m]] = True


@kernel(inline="always")
def _filter(p, t, work, meas, meas_trig, n):
    # a first-order lag per group, discretised exactly for a held input: at each new sample
    # of the group, x <- m + (x - m) exp(-samples / (rate tau)); between samples x holds.
    # A quad whose measurements drop out keeps its filter state.
    for g in range(4):
        if p.filter_decay[g] == 0.0:
            continue
        k = int(math.floor(t * p.filter_scale[g]))
        last = work.filt_k[g]
        keep = 0.0 if last < 0 else math.exp(-(k - last) * p.filter_decay[g])
        if k != last:
            work.filt_k[g] = k
        off = _GROUP_STATE[g]
        for i in range(n):
            b = L.NX * i + off
            x = work.filt[i]
            if k != last and not work.dropped[i]:
                for a in range(3):
                    x[off + a] = meas[b + a] + (x[off + a] - meas[b + a]) * keep
            for a in range(3):
                meas[b + a] = x[off + a]
        if g == _ATTITUDE:
            for i in range(n):
                for a in range(3):
                    angle = meas[L.NX * i + L.PHI + a]
                    meas_trig[i, C_PHI + a] = math.cos(angle)
                    meas_trig[i, S_PHI + a] = math.sin(angle)


@kernel(inline="always")
def _hold(p, work, meas, meas_trig, n):
    # a quad in a dropout gets its last measurement; every other quad's is kept for one
    for i in range(n):
        b = L.NX * i
        o = p.block + 3 * i
        if work.dropped[i]:
            for k in range(L.NX):
                meas[b + k] = work.held[i, k]
            for k in range(TRIG_WIDTH):
                meas_trig[i, k] = work.held_trig[i, k]
            for a in range(3):
                meas[o + a] = work.held_offset[i, a]
        else:
            for k in range(L.NX):
                work.held[i, k] = meas[b + k]
            for k in range(TRIG_WIDTH):
                work.held_trig[i, k] = meas_trig[i, k]
            for a in range(3):
                work.held_offset[i, a] = meas[o + a]


@kernel(forceinline=True)
def _sense(p, t, y, trig, work, meas, meas_trig):
    # measurement = true state at t + the error sample held at t; then the filters, then the
    # dropouts. The payload's states are not measured (a controller that reads them reads the
    # truth)
    n = p.n
    ka = sample_index(t, p.attitude_scale, p.attitude.shape[0])
    _add_held(y, p.position, sample_index(t, p.position_scale, p.position.shape[0]), L.X, n,
              meas)
    _add_held(y, p.attitude, ka, L.PHI, n, meas)
    _add_held(y, p.velocity, sample_index(t, p.velocity_scale, p.velocity.shape[0]), L.XD, n,
              meas)
    _add_held(y, p.rates, sample_index(t, p.rates_scale, p.rates.shape[0]), L.PHID, n, meas)
    for k in range(L.NX * n, p.block):
        meas[k] = y[k]
    _rotate_trig(trig, p.attitude_cos, p.attitude_sin, ka, n, meas_trig)
    if p.relative:
        _neighbour_offsets(p, t, y, n, meas)
    dropouts = p.drop_quad.shape[0] > 0
    if dropouts:
        _mark_dropped(p, t, work, n)
    if p.filtered:
        _filter(p, t, work, meas, meas_trig, n)
    if dropouts:
        _hold(p, work, meas, meas_trig, n)


@kernel(forceinline=True)
def _diagnostics(p, t, meas, meas_trig, work, out):
    # what the controller was given: the measured groups, the neighbours' mean offset (the
    # measured one, or the one the formation terms form from the measured positions) and
    # whether the quad's measurements were held
    n = p.n
    for i in range(n):
        row = out[i]
        for g in range(4):
            b = L.NX * i + _GROUP_STATE[g]
            for a in range(3):
                row[3 * g + a] = meas[b + a]
    for a in range(3):
        total = 0.0
        for i in range(n):
            total += meas[L.NX * i + a]
        for i in range(n):
            if p.relative:
                out[i, 12 + a] = meas[p.block + 3 * i + a]
            else:
                out[i, 12 + a] = (total - n * meas[L.NX * i + a]) / (n - 1)
    for i in range(n):
        out[i, 15] = 1.0 if (p.drop_quad.shape[0] > 0 and work.dropped[i]) else 0.0


def noisy_work(n: int) -> NoisySensorsWork:
    """Fresh memory of the noisy sensors for n quads: no measurement held, no filter sample."""
    return NoisySensorsWork(
        held=np.zeros((n, L.NX)), held_trig=np.zeros((n, TRIG_WIDTH)),
        held_offset=np.zeros((n, 3)), filt=np.zeros((n, L.NX)),
        filt_k=np.full(4, -1, dtype=np.int64), dropped=np.zeros(n, dtype=np.bool_))


def neighbour_block(scenario) -> int:
    """The index in ``meas`` where the sensors write each quad's measured mean offset of its
    neighbours (``sensors.neighbours``), or -1 when the formation terms form it from the
    measured positions."""
    if resolve_neighbours(scenario.sensors, scenario.sim.dt) is None:
        return -1
    return get("plant", scenario.plant.model).n_states(scenario)


_MEASURED = tuple(
    Diagnostic(f"measured_{group}", 3, units=UNITS[group], dim=dim, coords=coords,
               long_name=f"{what} the controller was given: true {what} + held noise + bias, "
                         f"filtered, held in a dropout")
    for group, what, dim, coords in (
        ("position", "position", "axis", ("x", "y", "z")),
        ("velocity", "velocity", "axis", ("x", "y", "z")),
        ("attitude", "attitude", "angle", ("phi", "theta", "psi")),
        ("rates", "Euler rates", "angle", ("phi", "theta", "psi"))))


class NoisySensors(Sensors):
    """Each quad's position, velocity, attitude and Euler rates with held white noise and a
    constant bias (``sensors.preset`` and the group keys, docs/sensors.md), optionally filtered;
    the neighbours' offsets (``sensors.neighbours``); dropouts (``faults``, kind sensor). The
    errors are generated at assembly from the scenario seed's ``sensors.*`` streams."""

    kind = "noisy"
    label = "noisy measurements"
    params_type = NoisySensorsParams
    measures_neighbours = True
    faults = ("sensor",)
    memory_keys = ("sensors.rate", "sim.t_final")
    diagnostics = _MEASURED + (
        Diagnostic("measured_neighbour_offset", 3, units="m", dim="axis",
                   coords=("x", "y", "z"),
                   long_name="mean offset p_j - p_i of the quad's neighbours as its controller "
                             "was given it"),
        Diagnostic("sensor_dropout", flag=True,
                   long_name="1 while the quad's controller holds its last measurement"))

    def params(self, scenario, context):
        n, dt = scenario.formation.n, scenario.sim.dt
        levels = resolve(scenario.sensors, dt)
        bias = biases(scenario.sim.seed, n, levels)
        tables = {g: noise_table(scenario.sim.seed, g, levels[g], bias[g], scenario.sim.t_final)
                  for g in GROUPS}
        scales = {f"{g}_scale": sample_scale(levels[g]) for g in GROUPS}
        attitude_cos, attitude_sin = trig_tables(tables["attitude"])
        rate = np.array([levels[g].rate for g in GROUPS], dtype=float)
        tau = np.array([levels[g].filter_time_constant for g in GROUPS], dtype=float)
        drops = [f for f in scenario.faults if f.kind == "sensor"]
        nb = resolve_neighbours(scenario.sensors, dt)
        block = get("plant", scenario.plant.model).n_states(scenario)
        return NoisySensorsParams(
            n=n, **tables, attitude_cos=attitude_cos, attitude_sin=attitude_sin, **scales,
            bias=np.stack([bias[g] for g in GROUPS]),
            sigma=np.array([levels[g].sigma for g in GROUPS], dtype=float), rate=rate,
            filtered=bool((tau > 0.0).any()), filter_scale=rate * (1.0 + ROUND_UP),
            filter_decay=np.divide(1.0, rate * tau, out=np.zeros(4), where=tau > 0.0),
            drop_quad=np.array([f.quad - 1 for f in drops], dtype=np.int64),
            drop_start=np.array([f.at for f in drops], dtype=float),
            drop_end=np.array([f.at + f.duration for f in drops], dtype=float),
            relative=nb is not None,
            neighbour=neighbour_table(scenario.sim.seed, n, nb, scenario.sim.t_final),
            neighbour_scale=neighbour_scale(nb),
            block=block)

    def check_scenario(self, scenario):
        check_scenario(scenario)

    def work(self, scenario, context):
        return noisy_work(scenario.formation.n)

    def sense_kernel(self):
        return _sense

    def diagnostics_kernel(self):
        return _diagnostics

    def memory(self, scenario):
        n = scenario.formation.n
        levels = resolve(scenario.sensors, scenario.sim.dt)
        nb = resolve_neighbours(scenario.sensors, scenario.sim.dt)
        return (table_bytes(levels, n, scenario.sim.t_final)
                + neighbour_bytes(nb, n, scenario.sim.t_final))

    def series(self, params, times):
        """Each group's constant bias per quad (``sensor_bias_<group>``), with its noise sigma
        and measurement rate as attributes."""
        out = {}
        dims = ("axis", "axis", "angle", "angle")
        for g, (group, dim) in enumerate(zip(GROUPS, dims, strict=True)):
            out[f"sensor_bias_{group}"] = (("quad", dim), params.bias[g], {
                "units": UNITS[group], "long_name": f"constant bias of the {group} measurement",
                "noise_sigma": params.sigma[g], "measurement_rate_hz": params.rate[g]})
        return out


NOISY = register(NoisySensors())
