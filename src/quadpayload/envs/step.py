"""What an environment step gives after the integration, for every stepped world in one compiled
call: the reward and the termination (envs/rewards.py), the truncation at ``sim.t_final``, the
observation (envs/observations.py: of the measured state at the new sample, or of the true
state at an episode's end) and the action remembered for the smoothness term."""

from __future__ import annotations

from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel
from quadpayload.envs.observations import observe_world
from quadpayload.envs.rewards import WHY, reward_world

DIVERGED = len(WHY)   # the termination code of a world whose loop diverged


@kernel(forceinline=False)
def after_step(ws, y, measured, ref, u, half_ranges, n, has_payload, weights, ground_tolerance,
               payload_bound, d_safe, a, a_before, status, steps, n_steps, reward, code,
               truncated, command, obs):
    """For each world w of ``ws``, just advanced one control period: ``reward[w]`` and
    ``code[w]`` (0: none, an index into ``WHY``, or :data:`DIVERGED` where the run's
    ``status[w, 0]`` is not completed) of its true state ``y[w]`` under the clipped actions
    ``a[w]``; ``truncated[w]`` at step ``n_steps`` unless it terminated; ``obs[w]`` of its
    measured rows ``measured[w]`` and the controller's new command from its held inputs
    ``u[w]``, or, at its episode's end, of ``y[w]`` and the last command; then
    ``a_before[w] = a[w]``."""
    for k in range(ws.shape[0]):
        w = ws[k]
        r, c = reward_world(w, y, ref, a, a_before, n, has_payload, weights, ground_tolerance,
                            payload_bound, d_safe)
        if status[w, 0] != L.ST_COMPLETED:
            c = DIVERGED
        reward[w] = r
        code[w] = c
        truncated[w] = c == 0 and steps[w] >= n_steps
        for i in range(n):
            for j in range(4):
                a_before[w, i, j] = a[w, i, j]
        if c != 0 or truncated[w]:
            observe_world(w, y, ref, u, half_ranges, False, n, has_payload, command, obs)
        else:
            observe_world(w, measured, ref, u, half_ranges, True, n, has_payload, command, obs)
