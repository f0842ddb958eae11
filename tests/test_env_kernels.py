"""The environments' observation and reward kernels (envs/observations.py, envs/rewards.py)
against the documented formulas written here in whole-array numpy (docs/learning.md,
"Observations" and "Rewards and terminations"), on random states of several worlds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadpayload.config.scenario import load_scenario
from quadpayload.core import layout as L
from quadpayload.core.plants.quadrotor import quad_params
from quadpayload.envs.actions import KINDS, apply
from quadpayload.envs.observations import OBS_WIDTH, observe
from quadpayload.envs.rewards import WHY, RewardWeights, reward_world, weight_vector

W, N = 5, 3
HALF = np.array([20.0, 10.0, 10.0, 3.0])
pytestmark = pytest.mark.slow   # compiles the two kernels (not in the disk cache of a fresh clone)


def _heading(v, psi):
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1], v[..., 2]],
                    axis=-1)


def _world(seed, spread):
    rng = np.random.default_rng(seed)
    plant = rng.normal(0.0, spread, (W, L.NX * N + L.NPAY))
    ref = rng.normal(0.0, spread, (W, N + 1, L.NREF))
    return rng, plant, ref


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), has_payload=st.booleans(),
       spread=st.sampled_from([0.1, 1.0, 5.0]))
def test_the_observation_is_the_documented_one(seed, has_payload, spread):
    rng, plant, ref = _world(seed, spread)
    u = rng.normal(0.0, 10.0, (W, N, 4))
    command = np.zeros((W, N, 4))
    out = np.zeros((W, N, OBS_WIDTH), dtype=np.float32)
    ws = np.array([0, 2, 3])
    observe(ws, plant, ref, u, HALF, True, N, has_payload, command, out)

    q = plant[:, :L.NX * N].reshape(W, N, L.NX)
    psi = q[..., L.PSI]
    want = np.zeros((W, N, OBS_WIDTH))
    want[..., 0:3] = _heading(q[..., 0:3] - ref[:, :N, L.R_POS:L.R_POS + 3], psi)
    want[..., 3:6] = _heading(q[..., 6:9] - ref[:, :N, L.R_VEL:L.R_VEL + 3], psi)
    want[..., 6], want[..., 7] = q[..., L.PHI], q[..., L.THETA]
    want[..., 8] = np.angle(np.exp(1j * (psi - ref[:, :N, L.R_PSI])))
    want[..., 9:12] = q[..., 9:12]
    if has_payload:
        p = plant[:, L.NX * N:][:, None, :]
        rp = ref[:, N][:, None, :]
        want[..., 12:15] = _heading(p[..., 0:3] - q[..., 0:3], psi)
        want[..., 15:18] = _heading(np.broadcast_to(p[..., 0:3] - rp[..., 0:3], (W, N, 3)), psi)
        want[..., 18:21] = _heading(np.broadcast_to(p[..., 3:6] - rp[..., 3:6], (W, N, 3)), psi)
    want_command = u / HALF - np.array([1.0, 0.0, 0.0, 0.0])
    want[..., 21:25] = want_command
    np.testing.assert_allclose(out[ws], want[ws].astype(np.float32), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(command[ws], want_command[ws], rtol=1e-14)
    assert not out[[1, 4]].any() and not command[[1, 4]].any()   # worlds not asked for

    # at an episode's end the last command stays, whatever the held inputs are now
    observe(ws, plant, ref, 2.0 * u, HALF, False, N, has_payload, command, out)
    np.testing.assert_allclose(command[ws], want_command[ws], rtol=1e-14)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), has_payload=st.booleans(),
       spread=st.sampled_from([0.3, 2.0]), d_safe=st.sampled_from([0.0, 1.0, 3.0]))
def test_the_reward_and_terminations_are_the_documented_ones(seed, has_payload, spread, d_safe):
    rng, plant, ref = _world(seed, spread)
    a = rng.uniform(-1.0, 1.0, (W, N, 4))
    a_before = rng.uniform(-1.0, 1.0, (W, N, 4))
    weights = RewardWeights(alive=1.0, payload=2.0, formation=0.5, separation=10.0, effort=0.1,
                            smoothness=0.2)
    tolerance, bound = 0.05, 1.5
    reward, code = np.array([reward_world(w, plant, ref, a, a_before, N, has_payload,
                                          weight_vector(weights), tolerance, bound, d_safe)
                             for w in range(W)]).T

    q = plant[:, :L.NX * N].reshape(W, N, L.NX)[..., 0:3]
    slot = np.linalg.norm(q - ref[:, :N, 0:3], axis=-1).mean(axis=1)
    payload = (np.linalg.norm(plant[:, L.NX * N: L.NX * N + 3] - ref[:, N, 0:3], axis=-1)
               if has_payload else np.zeros(W))
    i, j = np.triu_indices(N, 1)
    d = np.linalg.norm(q[:, i] - q[:, j], axis=-1)
    crowding = np.maximum(0.0, 1.0 - d / d_safe).sum(axis=1) if d_safe else np.zeros(W)
    want = (1.0 + 2.0 * np.exp(-payload) + 0.5 * np.exp(-slot) - 10.0 * crowding
            - 0.1 * (a ** 2).mean(axis=(1, 2)) - 0.2 * ((a - a_before) ** 2).mean(axis=(1, 2)))
    np.testing.assert_allclose(reward, want, rtol=1e-12, atol=1e-12)
    why = np.full(W, "", dtype=object)
    why[payload > bound] = WHY[1]
    if d_safe:
        why[(d < d_safe).any(axis=1)] = WHY[2]
    why[(q[..., 2] < -tolerance).any(axis=1)] = WHY[3]
    assert [WHY[int(c)] for c in code] == list(why)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(KINDS))
def test_the_actions_map_to_the_documented_inputs(seed, kind):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1.5, 1.5, (W, N, 4))          # beyond [-1, 1] too: clipped
    base = rng.normal(0.0, 10.0, (W, N, 4))
    s = load_scenario("paper-nsmc")
    quad = quad_params(s.quadrotor, s.plant)
    f_max, d_over_b, scale = 7.0, quad.d_over_b, 0.1
    u, a_clipped = base.copy(), np.zeros((W, N, 4))
    ws = np.array([1, 4])
    apply(ws, a, KINDS.index(kind), HALF, scale, f_max, quad, a_clipped, u)

    c = np.clip(a, -1.0, 1.0)
    if kind == "residual":
        want = base + scale * HALF * c
    elif kind == "thrust_torques":
        want = HALF * (c + np.array([1.0, 0.0, 0.0, 0.0]))
    else:   # eq. 2 of the rotor forces (a + 1) / 2 of [0, f_max]
        f = 0.5 * (c + 1.0) * f_max
        want = np.stack([f.sum(axis=-1), f[..., 3] - f[..., 1], f[..., 2] - f[..., 0],
                         d_over_b * (-f[..., 0] + f[..., 1] - f[..., 2] + f[..., 3])], axis=-1)
    np.testing.assert_allclose(u[ws], want[ws], rtol=1e-13, atol=1e-12)
    np.testing.assert_array_equal(a_clipped[ws], c[ws])
    np.testing.assert_array_equal(u[[0, 2, 3]], base[[0, 2, 3]])   # worlds not stepped
