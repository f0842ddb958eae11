"""Policies as contestants (docs/learning.md, "A policy on the leaderboard"): what a policy
declares, a saved linear policy, and one policy episode run as the field study runs a
controller.

A policy maps observations (W, N, 25) to actions (W, N, 4) of its action type, on the
environment of its base scenario with its overrides (``sim.control_rate`` it was trained at,
say). A policy is given as a spec: the path of a saved policy (``.json``, :meth:`LinearPolicy.save`)
or ``module:attribute`` naming a :class:`Policy`, or a plain callable of the observations
(then ``residual:nsmc`` on ``field-nsmc``).
"""

from __future__ import annotations

import hashlib
import importlib
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from quadpayload.envs.actions import ACTION_WIDTH, DEFAULT_RESIDUAL_SCALE, residual_controller
from quadpayload.envs.episodes import DEFAULT_ACTION, DEFAULT_SCENARIO, Episodes
from quadpayload.envs.observations import OBS_WIDTH

FORMAT = "quadpayload-policy/1"
# an episode ends as a run does: by divergence or at sim.t_final (no ground, separation or
# payload-error termination), so a policy is judged on the same outcomes as the controllers
RUN_TERMINATIONS = {"ground_tolerance_m": math.inf, "separation_m": 0.0,
                    "payload_error_bound_m": math.inf}


@dataclass(frozen=True, eq=False)
class Policy:
    """A policy and the environment it acts in: ``label`` (its name on the leaderboard),
    ``action`` (``rotor_forces``, ``thrust_torques`` or ``residual:<controller>``), the
    residual's scale, the base scenario and the overrides it was trained with. Subclasses
    define :meth:`__call__`."""

    label: str
    action: str = DEFAULT_ACTION
    residual_scale: float = DEFAULT_RESIDUAL_SCALE
    base: str = DEFAULT_SCENARIO
    overrides: Mapping = field(default_factory=dict)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def fingerprint(self) -> str:
        """What identifies the policy in a study's fingerprint (a changed policy is a new
        study): its declaration, and its parameters where it has them."""
        return json.dumps(self.declaration(), sort_keys=True, default=str)

    def declaration(self) -> dict:
        return {"label": self.label, "action": self.action,
                "residual_scale": self.residual_scale, "base": self.base,
                "overrides": dict(self.overrides), "type": type(self).__qualname__}


@dataclass(frozen=True, eq=False)
class CallablePolicy(Policy):
    """A plain function of the observations as a policy."""

    fn: Callable | None = None

    def __call__(self, obs):
        return self.fn(obs)

    def declaration(self) -> dict:
        name = f"{getattr(self.fn, '__module__', '?')}:{getattr(self.fn, '__qualname__', '?')}"
        return super().declaration() | {"function": name}


@dataclass(frozen=True, eq=False)
class LinearPolicy(Policy):
    """a = tanh(K obs + k0) per quad, shared by the quads: K (4, 25), k0 (4,)
    (examples/learning/train_residual.py trains one)."""

    K: np.ndarray = field(default_factory=lambda: np.zeros((ACTION_WIDTH, OBS_WIDTH)))
    k0: np.ndarray = field(default_factory=lambda: np.zeros(ACTION_WIDTH))

    N_PARAMS = ACTION_WIDTH * (OBS_WIDTH + 1)

    @classmethod
    def of_vector(cls, params, **declared) -> LinearPolicy:
        """The policy of the flat parameter vector (K row by row, then k0)."""
        p = np.asarray(params, dtype=np.float64)
        if p.shape != (cls.N_PARAMS,):
            raise ValueError(f"a linear policy has {cls.N_PARAMS} parameters, got {p.shape}")
        return cls(K=p[:ACTION_WIDTH * OBS_WIDTH].reshape(ACTION_WIDTH, OBS_WIDTH),
                   k0=p[ACTION_WIDTH * OBS_WIDTH:].copy(), **declared)

    def __call__(self, obs):
        return np.tanh(np.asarray(obs) @ self.K.T + self.k0).astype(np.float32)

    def declaration(self) -> dict:
        digest = hashlib.sha256(np.ascontiguousarray(self.K).tobytes()
                                + np.ascontiguousarray(self.k0).tobytes()).hexdigest()[:16]
        return super().declaration() | {"parameters": digest}

    def save(self, path: str | Path) -> Path:
        """Write the policy as JSON (:func:`load_policy` reads it back)."""
        path = Path(path)
        data = {"format": FORMAT, "kind": "linear", "label": self.label,
                "action": self.action, "residual_scale": self.residual_scale,
                "base": self.base, "overrides": dict(self.overrides),
                "K": self.K.tolist(), "k0": self.k0.tolist()}
        path.write_text(json.dumps(data, indent=1) + "\n")
        return path


def _read_saved(path: Path) -> LinearPolicy:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"--policy {path}: not a readable policy file ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"--policy {path}: not a saved policy (its 'format' is not {FORMAT!r};"
                         f" LinearPolicy.save writes one)")
    if data.get("kind") != "linear":
        raise ValueError(f"--policy {path}: kind {data.get('kind')!r}; allowed: 'linear'")
    known = {"format", "kind", "label", "action", "residual_scale", "base", "overrides", "K",
             "k0"}
    extra = sorted(set(data) - known)
    if extra:
        raise ValueError(f"--policy {path}: unknown key {extra[0]!r}; known: "
                         f"{', '.join(sorted(known))}")
    try:
        K = np.asarray(data["K"], dtype=np.float64)
        k0 = np.asarray(data["k0"], dtype=np.float64)
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"--policy {path}: K ({ACTION_WIDTH}, {OBS_WIDTH}) and k0 "
                         f"({ACTION_WIDTH},) numbers are required") from None
    if K.shape != (ACTION_WIDTH, OBS_WIDTH) or k0.shape != (ACTION_WIDTH,) \
            or not (np.isfinite(K).all() and np.isfinite(k0).all()):
        raise ValueError(f"--policy {path}: K must be finite ({ACTION_WIDTH}, {OBS_WIDTH}) and "
                         f"k0 finite ({ACTION_WIDTH},); got {K.shape} and {k0.shape}")
    return LinearPolicy(label=str(data.get("label") or path.stem), K=K, k0=k0,
                        action=str(data.get("action", DEFAULT_ACTION)),
                        residual_scale=float(data.get("residual_scale",
                                                      DEFAULT_RESIDUAL_SCALE)),
                        base=str(data.get("base", DEFAULT_SCENARIO)),
                        overrides=dict(data.get("overrides") or {}))


def _imported(spec: str) -> Policy:
    module, _, name = spec.partition(":")
    try:
        obj = importlib.import_module(module)
        for part in name.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"--policy {spec}: cannot import it ({exc}); allowed: a saved policy "
                         f"(.json) or module:attribute") from None
    if isinstance(obj, Policy):
        return obj
    if callable(obj):
        return CallablePolicy(label=name.rsplit(".", 1)[-1], fn=obj)
    raise ValueError(f"--policy {spec}: {type(obj).__name__} is neither a Policy nor callable")


def load_policy(spec) -> Policy:
    """The policy of ``spec``: a :class:`Policy` (returned as it is), the path of a saved
    policy (``.json``) or ``module:attribute`` (a Policy, or a callable of the observations).
    Its action type is checked here (ValueError naming the allowed ones)."""
    if isinstance(spec, Policy):
        policy = spec
    elif isinstance(spec, Path) or (isinstance(spec, str) and spec.endswith(".json")):
        path = Path(spec)
        if not path.is_file():
            raise ValueError(f"--policy {spec}: no such file; allowed: a saved policy (.json) "
                             f"or module:attribute")
        policy = _read_saved(path)
    elif isinstance(spec, str) and ":" in spec:
        policy = _imported(spec)
    else:
        raise ValueError(f"--policy {spec!r}: a saved policy (.json) or module:attribute")
    residual_controller(policy.action)
    if not policy.label or "," in policy.label:
        raise ValueError(f"--policy {spec}: label {policy.label!r}: a non-empty name without "
                         f"commas")
    return policy


def run_episode(policy: Policy, base: str, overrides: Mapping):
    """The run of ``policy`` on scenario ``base`` with ``overrides`` (sim.seed among them):
    one episode to ``sim.t_final`` that only a divergence ends, returned as the run's
    :class:`~quadpayload.sim.results.Result`, as a batch run of the same scenario returns it.
    Raises ScenarioError / ValueError for a scenario the environment refuses."""
    episodes = Episodes(base, dict(overrides), action=policy.action,
                        residual_scale=policy.residual_scale, termination=RUN_TERMINATIONS)
    try:
        episodes.reset(0, episodes.scenario.sim.seed)
        active = np.ones(1, bool)
        while True:
            actions = policy(episodes.obs)
            _, terminated, truncated, _ = episodes.step(actions, active)
            if terminated[0] or truncated[0]:
                return episodes.worlds.result(0)
    finally:
        episodes.worlds.close()
