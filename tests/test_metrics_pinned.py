"""The whole metrics.json mapping of fixed runs against stored values: a change of how the
metrics are computed (their array form over quads, the nearest-neighbour search) must give the
same numbers, to 1e-12 where the order of a sum may change.

The runs are built here from seeded generators (no simulation, so the engine's numbers do not
enter): quads that drift on a ring, on a lattice with tied neighbours, and two that pass through
one point; errors that decay with noise on them, chattering inputs, a payload with slack cables,
rotors at their limits. ``tests/data/metrics-pinned.json`` holds their metrics, written by
``python tests/test_metrics_pinned.py``; rewrite it only when a metric's definition changes.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from quadpayload.sim.metrics import compute_metrics

PINNED = Path(__file__).parent / "data" / "metrics-pinned.json"

# name: (quads, samples, with payload, with rotors, windows (steady, transient) [s] or None for
# the defaults (a run shorter than them), layout of the quads, each quad's drift per sample as
# a share of the layout's spacing); more than 64 quads take the k-d tree's path
CASES = {
    "two-quads": (2, 301, True, True, (1.0, 0.5), "ring", 0.02),
    "five-quads": (5, 301, False, False, (1.0, 0.5), "ring", 0.02),
    "five-quads-short": (5, 301, True, False, None, "ring", 0.02),
    "seventy-quads": (70, 201, True, True, (0.8, 0.3), "ring", 0.02),
    "lattice": (100, 121, False, True, (0.5, 0.2), "lattice", 0.001),
    "crossing": (40, 151, True, False, (0.5, 0.9), "crossing", 0.02),
    "drifting": (100, 61, True, False, (0.2, 0.1), "ring", 0.1),
}


def _positions(rng, n: int, n_t: int, layout: str, drift: float,
               time: np.ndarray) -> np.ndarray:
    """(T, N, 3) [m]: a layout translated along a common path, with each quad's own drift."""
    if layout == "lattice":   # a square grid of 1 m: four tied nearest neighbours
        side = math.ceil(math.sqrt(n))
        k = np.arange(n)
        base = np.stack([k % side, k // side, np.zeros(n)], axis=1).astype(float)
    else:                     # a ring of radius 2 m
        a = 2.0 * np.pi * np.arange(n) / n
        base = np.stack([2.0 * np.cos(a), 2.0 * np.sin(a), np.zeros(n)], axis=1)
    path = np.stack([time, 0.5 * time, 8.0 * (1.0 - np.exp(-time))], axis=1)
    spacing = 1.0 if layout == "lattice" else 4.0 * np.pi / n
    steps = rng.standard_normal((n_t, n, 3))
    steps[0] = 0.0            # the layout itself at t = 0 (the lattice's ties exact)
    walk = np.cumsum(steps, axis=0) * drift * spacing
    p = base[None] + path[:, None, :] + walk
    if layout == "crossing":  # quads 1 and 2 swap places through one point at mid-run
        s = np.linspace(0.0, 1.0, n_t)[:, None]
        mid = 0.5 * (base[0] + base[1])
        p[:, 0] = path + base[0] + s * (base[1] - base[0])
        p[:, 1] = path + base[1] + s * (base[0] - base[1])
        p[n_t // 2, 0] = p[n_t // 2, 1] = path[n_t // 2] + mid
    return p


def case_arrays(name: str) -> tuple[tuple, dict]:
    """The positional and keyword arguments of :func:`compute_metrics` of case ``name``."""
    n, n_t, with_payload, with_rotors, windows, layout, drift = CASES[name]
    rng = np.random.default_rng(sorted(CASES).index(name))
    time = np.arange(n_t) * 0.01
    position = _positions(rng, n, n_t, layout, drift, time)
    decay = np.exp(-time / 0.4)[:, None, None]
    error = (rng.standard_normal((1, n, 3)) * decay
             + 0.01 * rng.standard_normal((n_t, n, 3)))
    hover = 10.8 + rng.standard_normal(n)
    square = np.sign(np.sin(2.0 * np.pi * 12.0 * time))     # chattering above 5 Hz
    u = 0.3 * rng.standard_normal((n_t, n, 4))
    u[:, :, 0] += hover + 0.5 * np.sin(2.0 * np.pi * time)[:, None]
    u[:, :, 1] += square[:, None] * rng.random(n)
    u[:, :, 3] = np.where(time < 0.5, 2.0, -1.0)[:, None]   # a step, then constant
    kwargs = {"status": "completed", "message": f"pinned case {name}"}
    if windows is not None:
        kwargs["steady_window"], kwargs["transient"] = windows
    if with_payload:
        payload = position.mean(axis=1) - [0.0, 0.0, 3.5]
        kwargs["payload_position"] = payload
        kwargs["payload_position_d"] = payload + 0.05 * rng.standard_normal((n_t, 3))
        kwargs["tension"] = np.maximum(rng.normal(3.0, 2.0, (n_t, n)), 0.0)   # slack at 0
    if with_rotors:
        force = rng.uniform(0.0, 6.0, (n_t, n, 4))
        kwargs["rotor_force"] = force
        kwargs["rotor_saturated"] = (force > 5.7).astype(float)
        # what the controller asked for: the demand reaches past both limits
        kwargs.update(commanded=u - 11.0, rotor_demand=1.1 * force - 0.2, f_max=5.7,
                      actuators="rotors", safety=0.5)
    return (time, position, error, u), kwargs


def case_metrics(name: str) -> dict:
    args, kwargs = case_arrays(name)
    return compute_metrics(*args, **kwargs)


def _assert_same(got, want, where: str = "") -> None:
    """Same structure and strings; numbers to 1e-12 relative, infinities equal."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and list(got) == list(want), where
        for key in want:
            _assert_same(got[key], want[key], f"{where}.{key}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), where
        for k, (g, w) in enumerate(zip(got, want, strict=True)):
            _assert_same(g, w, f"{where}[{k}]")
    elif isinstance(want, float) and not isinstance(want, bool):
        assert isinstance(got, float), where
        assert got == pytest.approx(want, rel=1e-12, abs=0.0), (where, got, want)
    else:
        assert got == want and type(got) is type(want), (where, got, want)


@pytest.fixture(scope="module")
def pinned() -> dict:
    return json.loads(PINNED.read_text())


def test_the_pinned_file_holds_every_case(pinned):
    assert sorted(pinned) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_metrics_equal_the_pinned_values(name, pinned):
    got = json.loads(json.dumps(case_metrics(name)))   # as metrics.json holds them
    _assert_same(got, pinned[name], name)


def test_the_cases_reach_what_they_are_for(pinned):
    # guards that the cases test something: the crossing quads meet (distance 0) before the
    # transient, the lattice's nearest neighbours stay near 1 m, the short case says it is short
    assert pinned["crossing"]["min_quad_distance_m"] == 0.0
    assert pinned["crossing"]["min_quad_distance_after_transient_m"] > 0.0   # met before it
    assert 0.9 < pinned["lattice"]["min_quad_distance_m"] < 1.0
    assert pinned["five-quads-short"]["short_run"] is True
    assert pinned["two-quads"]["short_run"] is False
    assert "rotor_saturation_fraction" in pinned["lattice"]["quads"][0]


if __name__ == "__main__":
    # one line per case: the file is data, not read by eye
    text = "{\n" + ",\n".join(f"{json.dumps(name)}: {json.dumps(case_metrics(name))}"
                              for name in sorted(CASES)) + "\n}\n"
    PINNED.write_text(text)
    print(f"wrote {PINNED.name}: {len(CASES)} cases", file=sys.stderr)
