"""Draw docs/figures/crosscheck.png: the rigid-payload plant against MuJoCo replaying its
inputs (quadpayload.sim.crosscheck; docs/model.md, Rigid payload).

    python docs/crosscheck_figure.py [--t-final 5] [--out docs/figures/crosscheck.png]

Needs the ``crosscheck`` extra (``mujoco``). Prints the largest position and attitude errors.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

DOCS = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from quadpayload import simulate
    from quadpayload.sim.crosscheck import crosscheck, crosscheck_scenario
    from quadpayload.viz.style import save_figure

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-final", type=float, default=5.0)
    parser.add_argument("--out", type=Path, default=DOCS / "figures" / "crosscheck.png")
    args = parser.parse_args(argv)
    c = crosscheck(simulate(crosscheck_scenario(args.t_final)))
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    for a, name in enumerate("xyz"):
        axes[0].plot(c.time, c.position[:, a] - c.position[0, a], label=f"{name} quadpayload")
        axes[0].plot(c.time, c.mj_position[:, a] - c.position[0, a], "--",
                     label=f"{name} MuJoCo")
    axes[0].set_ylabel("payload position\nfrom its start [m]")
    axes[0].legend(ncol=3, fontsize=8)
    axes[1].plot(c.time, 1e3 * c.position_error)
    axes[1].set_ylabel("position difference [mm]")
    axes[2].plot(c.time, np.degrees(c.attitude_error))
    axes[2].set_ylabel("attitude difference [deg]")
    axes[2].set_xlabel("time [s]")
    fig.suptitle("rigid payload: quadpayload against MuJoCo replaying the same inputs")
    fig.tight_layout()
    save_figure(fig, args.out.with_suffix(""), ("png",), dpi=100)
    print(f"written  {args.out}: max position difference {1e3 * c.position_error.max():.3f} mm, "
          f"max attitude difference {np.degrees(c.attitude_error.max()):.4f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
