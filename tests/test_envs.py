"""The learning environments (quadpayload.envs): a stepped episode is the run itself, the
vector environment is the single one bit for bit, autoreset, Gymnasium's checker and the
refusals of bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import quadpayload as qp
from quadpayload.config.scenario import ScenarioError
from quadpayload.envs import ENV_ID
from quadpayload.envs.transport import TransportEnv
from quadpayload.envs.vector import TransportVectorEnv

SHORT = {"sim.t_final": 0.3}


def _episode(env, actions):
    """(obs, reward, terminated, truncated) of every step under ``actions`` (T, N, 4)."""
    out = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append((obs, r, term, trunc))
        if term or trunc:
            break
    return out


@pytest.mark.slow   # compiles the stepped entry points
def test_a_stepped_episode_is_the_run_bit_for_bit():
    env = gym.make(ENV_ID, overrides={"sim.t_final": 1.0})
    env.reset()
    done = False
    while not done:
        _, _, term, trunc, info = env.step(np.zeros((3, 4), np.float32))
        done = term or trunc
    assert trunc and info["status"] == "completed" and "payload_rms_m" in info["outcomes"]
    stepped = env.unwrapped.episodes.worlds.result(0)
    run = qp.simulate(qp.load_scenario("field-nsmc", {"sim.t_final": 1.0}))
    for name in ("time", "states", "diag", "theta_final"):
        assert np.array_equal(getattr(run, name), getattr(stepped, name), equal_nan=True), name


@pytest.mark.slow   # compiles the stepped entry points
def test_reset_with_a_seed_is_reproducible():
    env = TransportEnv(overrides=SHORT)
    actions = np.random.default_rng(3).uniform(-1, 1, (5, 3, 4)).astype(np.float32)
    runs = []
    for seed in (7, 7, 8):
        obs, _ = env.reset(seed=seed)
        runs.append([obs] + [o for o, *_ in _episode(env, actions)])
    assert all(np.array_equal(a, b) for a, b in zip(runs[0], runs[1], strict=True))
    assert not np.array_equal(runs[0][-1], runs[2][-1])


@pytest.mark.slow   # compiles the stepped entry points
def test_the_vector_environment_is_the_single_one_with_autoreset():
    W, T = 3, 70   # 0.3 s at 200 Hz: 60 steps, then the next episodes
    vec = gym.make_vec(ENV_ID, num_envs=W, overrides=SHORT, threads=2)
    assert isinstance(vec.unwrapped, TransportVectorEnv)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    actions = np.random.default_rng(5).uniform(-1, 1, (T, W, 3, 4)).astype(np.float32)
    obs, _ = vec.reset(seed=11)
    singles = [TransportEnv(overrides=SHORT) for _ in range(W)]
    first = [e.reset(seed=11 + w)[0] for w, e in enumerate(singles)]
    assert all(np.array_equal(obs[w], first[w]) for w in range(W))
    ended = np.zeros(W, bool)
    restarts = 0
    for k in range(T):
        obs, reward, term, trunc, info = vec.step(actions[k])
        for w, env in enumerate(singles):
            if ended[w]:   # NEXT_STEP: this step resets the world, its action ignored
                o, r, te, tr = env.reset()[0], 0.0, False, False
                restarts += 1
            else:
                o, r, te, tr, _ = env.step(actions[k, w])
            assert np.array_equal(obs[w], o) and reward[w] == r, (k, w)
            assert (term[w], trunc[w]) == (te, tr), (k, w)
        ended = term | trunc
        if ended.any():
            assert info["_outcomes"][ended].all() and not info["_outcomes"][~ended].any()
    assert restarts == W


@pytest.mark.slow   # compiles the stepped entry points
def test_the_compiled_share_steps_as_the_python_loop_over_worlds():
    # a thread steps its worlds in one compiled call (sim.engine.step_worlds); worlds whose parts
    # are outside the disk cache go through a Python loop over the same two calls: bit for bit
    # the same episodes, autoresets included
    W, T = 4, 70
    actions = np.random.default_rng(9).uniform(-1, 1, (T, W, 3, 4)).astype(np.float32)
    episodes = []
    for compiled_share in (True, False):
        vec = gym.make_vec(ENV_ID, num_envs=W, overrides=SHORT, threads=2)
        stepper = vec.unwrapped.episodes.worlds.stepper
        steps = [vec.reset(seed=2)[0]]
        if not compiled_share:
            stepper.compiled_share = False   # the stepper keeps to its Python loop
        steps += [vec.step(a)[:4] for a in actions]
        assert (stepper.typed_rows is not None) == compiled_share
        episodes.append(steps)
    for k, (a, b) in enumerate(zip(*episodes, strict=True)):
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True)), k


@pytest.mark.slow   # compiles the stepped entry points
@pytest.mark.parametrize("action", ["rotor_forces", "thrust_torques", "residual:nsmc",
                                    "residual:geometric"])
def test_gymnasiums_checker_passes_every_action_type(action):
    from gymnasium.utils.env_checker import check_env

    check_env(TransportEnv(overrides=SHORT, action=action), skip_render_check=True)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"action": "torques"}, "action: one of rotor_forces, thrust_torques, residual:"),
    ({"action": "residual:nope"}, "residual:geometric"),
    ({"scenario": "paper-nsmc", "action": "residual:geometric"},
     "residual:geometric does not apply to plant.model 'paper'"),
    ({"reward": {"speed": 1.0}}, "reward: unknown key 'speed'; known: alive"),
    ({"overrides": {"sim.control_delay": 0.01}}, "sim.control_delay: an environment applies"),
])
def test_bad_settings_are_refused_naming_what_is_allowed(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        TransportEnv(**{"overrides": SHORT, **kwargs})


def test_a_bad_key_is_refused_as_by_quadpayload_run():
    with pytest.raises(ScenarioError, match="sim.t_finale"):
        TransportEnv(overrides={"sim.t_finale": 1.0})


@pytest.mark.slow   # compiles the stepped entry points
@pytest.mark.parametrize(("action", "message"), [
    (np.zeros((2, 4)), r"shape \(3, 4\).*got shape \(2, 4\)"),
    (np.full((3, 4), np.nan), "finite values in \\[-1, 1\\], got NaN"),
])
def test_a_bad_action_is_refused(action, message):
    env = TransportEnv(overrides=SHORT)
    env.reset()
    with pytest.raises(ValueError, match=message):
        env.step(action)


@pytest.mark.slow   # a fresh interpreter makes the environment
def test_make_by_module_prefix_and_after_import_quadpayload():
    import subprocess
    import sys

    for first in ("import quadpayload, gymnasium", "import gymnasium, quadpayload"):
        code = (f"{first}; assert 'quadpayload.envs.transport' not in __import__('sys').modules;"
                " e = gymnasium.make('quadpayload/Transport-v0');"
                " print(e.observation_space.shape, e.action_space.shape)")
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             timeout=300)
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip() == "(3, 25) (3, 4)", first
    code = ("import gymnasium; e = gymnasium.make('quadpayload.envs:quadpayload/Transport-v0');"
            " print(e.observation_space.shape)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0 and out.stdout.strip() == "(3, 25)", out.stderr


@pytest.mark.slow   # compiles the stepped entry points
def test_pettingzoos_parallel_api_test_passes():
    from pettingzoo.test import parallel_api_test

    from quadpayload.envs.parallel import TransportParallelEnv

    env = TransportParallelEnv(overrides=SHORT)
    parallel_api_test(env, num_cycles=80)
    obs, _ = env.reset(seed=2)
    assert sorted(obs) == ["quad_1", "quad_2", "quad_3"]
    assert env.state().shape == (6 + 3 * 12,) == env.state_space.shape
    single = TransportEnv(overrides=SHORT)
    assert np.array_equal(single.reset(seed=2)[0][1], obs["quad_2"])


@pytest.mark.slow   # compiles the stepped entry points
def test_the_sb3_adapter_resets_an_ended_world_at_once():
    from quadpayload.envs.sb3 import TransportSB3VecEnv

    venv = TransportSB3VecEnv(2, overrides=SHORT)
    assert venv.seed(4) == [4, 5]
    obs = venv.reset()
    assert obs.shape == (2, 3, 25) and venv.action_space.shape == (3, 4)
    single = TransportEnv(overrides=SHORT)
    assert np.array_equal(obs[1], single.reset(seed=5)[0])
    zero = np.zeros((2, 3, 4), np.float32)
    for _ in range(59):
        obs, rewards, dones, infos = venv.step(zero)
        assert not dones.any() and infos == [{}, {}]
        assert rewards.dtype == np.float32 and rewards.shape == (2,)
    venv.step_async(zero)
    obs, rewards, dones, infos = venv.step_wait()
    assert dones.all() and all(i["TimeLimit.truncated"] for i in infos)
    assert all("payload_rms_m" in i["outcomes"] for i in infos)
    last = single
    for _ in range(60):
        o, *_ = last.step(zero[1])
    assert np.array_equal(infos[1]["terminal_observation"], o)
    assert np.array_equal(obs[1], single.reset()[0])   # the next episode's first observation
    assert venv.env_is_wrapped(object) == [False, False]
    assert venv.get_attr("num_envs") == [2, 2]
    assert len(venv.env_method("_seeds", 1, indices=[0])) == 1
    venv.close()


@pytest.mark.slow   # compiles the stepped entry points
def test_an_episode_ended_early_fails_on_the_study_measures():
    env = TransportEnv(overrides=SHORT, termination={"payload_error_bound_m": 1.0})
    env.reset()
    _, _, terminated, _, info = env.step(np.zeros((3, 4)))
    assert terminated and info["termination"] == "payload error beyond its bound"
    assert info["outcomes"]["success"] is False
    assert np.isnan(info["outcomes"]["payload_rms_m"])
