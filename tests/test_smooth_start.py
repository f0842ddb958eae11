"""The smooth start (``reference.smooth_start``): every quad's reference, and the payload's,
blends from its initial state to the formation trajectory with the quintic minimum-jerk blend
(core/formation.py). Checked on the circle leader, whose acceleration is not zero: at t = 0 the
start at rest, at t = T the trajectory with its derivatives, and in between velocity and
acceleration that match central differences of the position. No simulation runs here."""

from __future__ import annotations

import numpy as np
import pytest

from quadpayload import load_scenario
from quadpayload.core import layout as L
from quadpayload.core.dispatch import reference
from quadpayload.core.reference import payload_references, scenario_context
from quadpayload.core.stages import get

T_BLEND = 5.0
CIRCLE = {"kind": "circle", "radius": 5.0, "angular_rate": 0.3, "yaw": 0.5, "yaw_rate": 0.1}


def _references(smooth_start: float, plant: str = "paper"):
    s = load_scenario("paper-smc-known", {"leader": CIRCLE, "plant.model": plant,
                                          "reference.smooth_start": smooth_start,
                                          "initial.quad_yaw": -0.2})
    p = get("reference", "formation").params(s, scenario_context(s))

    def at(t: float) -> np.ndarray:
        out = np.zeros((s.formation.n + 1, L.NREF))  # the quads', then the payload's row
        reference(p, t, out)
        return out[:-1]

    return s, at


def test_the_start_is_the_initial_state_at_rest():
    s, at = _references(T_BLEND)
    ref = at(0.0)
    np.testing.assert_allclose(ref[:, L.R_POS:L.R_POS + 3], s.initial.quad_positions, atol=0)
    np.testing.assert_allclose(ref[:, L.R_VEL:L.R_VEL + 3], 0.0, atol=0)
    np.testing.assert_allclose(ref[:, L.R_ACC:L.R_ACC + 3], 0.0, atol=0)
    np.testing.assert_allclose(ref[:, L.R_PSI], -0.2, atol=0)
    np.testing.assert_allclose(ref[:, L.R_PSID:L.R_PSIDD + 1], 0.0, atol=0)


@pytest.mark.parametrize("t", [T_BLEND, T_BLEND + 3.0])
def test_from_the_blend_time_on_the_reference_is_the_formation_trajectory(t):
    _, blended = _references(T_BLEND)
    _, step = _references(0.0)
    np.testing.assert_allclose(blended(t), step(t), rtol=0, atol=1e-12)
    # and just before T it approaches them continuously, derivatives included
    np.testing.assert_allclose(blended(T_BLEND - 1e-6), step(T_BLEND - 1e-6), atol=1e-5)


def test_velocity_and_acceleration_are_the_derivatives_of_the_blend():
    _, at = _references(T_BLEND)
    h = 1e-4
    for t in (0.3, 1.7, 2.5, 4.1, 4.9):
        minus, mid, plus = at(t - h), at(t), at(t + h)
        for pos, vel in ((L.R_POS, L.R_VEL), (L.R_VEL, L.R_ACC)):
            np.testing.assert_allclose((plus[:, pos:pos + 3] - minus[:, pos:pos + 3]) / (2 * h),
                                       mid[:, vel:vel + 3], rtol=0, atol=2e-6)
        for ang, rate in ((L.R_PSI, L.R_PSID), (L.R_PSID, L.R_PSIDD)):
            np.testing.assert_allclose((plus[:, ang] - minus[:, ang]) / (2 * h), mid[:, rate],
                                       rtol=0, atol=2e-6)


def test_the_payload_reference_blends_from_its_initial_position():
    s, _ = _references(T_BLEND, plant="cable")
    start = np.array([0.5, 3.0, -0.001])
    times = np.array([0.0, 2.0, T_BLEND, 9.0])
    blended = payload_references(s, times, start)
    step = payload_references(s.model_copy(update={"reference": s.reference.model_copy(
        update={"smooth_start": 0.0})}), times)
    np.testing.assert_allclose(blended[0, L.R_POS:L.R_POS + 3], start, atol=0)
    np.testing.assert_allclose(blended[0, L.R_VEL:L.R_ACC + 3], 0.0, atol=0)
    np.testing.assert_allclose(blended[2:], step[2:], atol=1e-12)
    # the formation's payload: the leader moved by eq. 6's offset and L cos(alpha) down
    leader = _references(0.0)[1](9.0)[0]
    want = leader[0:3] + [0.0, -s.cable.length * np.sin(s.formation.alpha),
                          -s.cable.length * np.cos(s.formation.alpha)]
    np.testing.assert_allclose(step[3, 0:3], want, atol=1e-12)
