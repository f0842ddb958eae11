"""Helpers of the sensors' tests: a scenario's noisy-sensors bundle, and one measurement
through the generic stage function."""

from __future__ import annotations

import numpy as np

from quadpayload import load_scenario
from quadpayload.core import dispatch
from quadpayload.core.plants.quadrotor import TRIG_WIDTH, attitude_trig
from quadpayload.core.sensors import noisy_work
from quadpayload.sim.assemble import assemble


def sensors_of(sid: str, over: dict):
    """The noisy sensors' bundle of a scenario (2 s unless ``over`` says) and the scenario."""
    s = load_scenario(sid, {"sim.t_final": 2.0, **over})
    return assemble(s).loop.sensors, s


def measure(p, t: float, y: np.ndarray, with_trig: bool = False, work=None, offsets=False):
    """What the noisy sensors give at (t, y): the measured plant state with the other states
    of ``y`` as they are (and the trig of the measured angles; and the neighbour offsets,
    (N, 3), with ``offsets``). A fresh sensor memory unless ``work`` is given."""
    n = p.n
    meas = np.zeros(p.block + 3 * n)
    trig, meas_trig = np.zeros((n, TRIG_WIDTH)), np.zeros((n, TRIG_WIDTH))
    attitude_trig(y, n, trig)
    dispatch.sense(p, t, y, trig, noisy_work(n) if work is None else work, meas, meas_trig)
    out = [np.concatenate([meas[:p.block], y[p.block:]])]
    if with_trig:
        out.append(meas_trig)
    if offsets:
        out.append(meas[p.block:].reshape(n, 3))
    return out[0] if len(out) == 1 else tuple(out)
