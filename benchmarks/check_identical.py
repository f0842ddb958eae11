"""Bit-for-bit check of the realism parts' runs across a change of their kernels.

Usage::

    python benchmarks/check_identical.py --save before.npz     # on the revision before
    python benchmarks/check_identical.py --against before.npz  # on the changed tree

Runs a fixed set of scenarios (the field scenarios, paper-smc-known with every realism part,
variants with the sensors' filter, dropouts and neighbours channel, continuous and sampled,
and the reference stage's leader kinds with the geometric controller) and saves or compares
``simulate(...)``'s time, states, diag, final controller states, series and desired payload
position with ``np.array_equal`` (NaN equal to NaN). Exit status 1 on any difference.
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import quadpayload as qp  # noqa: E402

ROTORS = {"actuators.model": "rotors", "actuators.thrust_to_weight": 20.0,
          "actuators.time_constant": 0.02}
WIND = {"environment.model": "wind", "environment.wind.mean": [2.0, 0.0, 0.0],
        "environment.wind.turbulence": "dryden", "environment.wind.intensity": "moderate"}
SENSORS = {"sensors.preset": "mocap"}
ALL = {**ROTORS, **WIND, **SENSORS}
FEATURES = {"sensors.filter_time_constant": 0.02, "sensors.neighbours.sigma": 0.01,
            "faults": [{"kind": "sensor", "quad": 2, "at": 1.0, "duration": 0.5}]}

# (label, shipped scenario, overrides)
CASES = [
    ("field-nsmc", "field-nsmc", {}),
    ("field-smc-unknown", "field-smc-unknown", {}),
    ("paper-smc-known all parts", "paper-smc-known", ALL),
    ("paper-smc-known mocap", "paper-smc-known", SENSORS),
    ("paper-smc-known gps", "paper-smc-known", {"sensors.preset": "gps"}),
    ("paper-nsmc all parts", "paper-nsmc", ALL),
    ("cable-smc-unknown N=10 all parts", "cable-smc-unknown",
     {**ALL, "formation.n": 10, "initial.quad_positions": None}),
    ("paper-smc-known features", "paper-smc-known", {**ALL, **FEATURES}),
    ("field-smc-unknown features", "field-smc-unknown", FEATURES),
    ("paper-smc-known priority", "paper-smc-known",
     {**ALL, "actuators.saturation": "priority", "actuators.thrust_to_weight": 2.0}),
    # the reference stage: every leader kind, the smooth start, the geometric controller's
    # payload reference
    ("cable-geometric", "cable-geometric", {}),
    ("cable-geometric circle", "cable-geometric", {"leader.kind": "circle"}),
    ("cable-smc-known hover smooth start", "cable-smc-known",
     {"leader.kind": "hover", "reference.smooth_start": 2.0, "leader.yaw_rate": 0.1}),
    ("paper-smc-known waypoints", "paper-smc-known",
     {"leader.kind": "waypoints", "leader.points": [
         {"t": 0.0, "position": [0, 0, 8]}, {"t": 1.5, "position": [1, 2, 8.5], "yaw": 0.7},
         {"t": 3.0, "position": [2, 1, 8]}]}),
]


def arrays(t_final: float) -> dict[str, np.ndarray]:
    out = {}
    for label, sid, over in CASES:
        r = qp.simulate(qp.load_scenario(sid, {**over, "sim.t_final": t_final}))
        out[f"{label}|time"] = r.time
        out[f"{label}|states"] = r.states
        out[f"{label}|diag"] = r.diag
        out[f"{label}|theta_final"] = np.asarray(r.theta_final)
        out[f"{label}|payload_position_d"] = r.payload_position_d
        for name, (_, values, _) in sorted(r.series.items()):
            out[f"{label}|series:{name}"] = np.asarray(values)
        print(f"{label}: {r.message}, {r.time.shape[0]} samples", flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", help="write the arrays to this .npz")
    group.add_argument("--against", help="compare with the arrays of this .npz")
    ap.add_argument("--t-final", type=float, default=4.0)
    args = ap.parse_args(argv)
    now = arrays(args.t_final)
    if args.save:
        np.savez(args.save, **now)
        print(f"saved {len(now)} arrays to {args.save}")
        return 0
    ref = dict(np.load(args.against))
    bad = sorted(set(ref) ^ set(now))
    for key in sorted(set(ref) & set(now)):
        a, b = ref[key], now[key]
        if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
            bad.append(key)
    for key in bad:
        print(f"DIFFERENT: {key}")
    print(f"{len(ref)} arrays compared: {'all identical' if not bad else f'{len(bad)} differ'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
