"""The figures of a tune (``quadpayload tune``): the optimisation history (every trial's score,
the best so far, the default trial marked) and the parameters' importances."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from quadpayload.viz.style import OKABE_ITO, header, new_figure, save_figure, styled


@styled
def history_figure(trials: pd.DataFrame, title: str):
    """Score per trial (``number``, ``score``, ``default`` columns) and the best so far."""
    fig = new_figure((7.2, 3.4))
    ax = fig.add_subplot(1, 1, 1)
    number = trials["number"].to_numpy()
    value = trials["score"].to_numpy(dtype=float)
    ax.plot(number, value, "o", color=OKABE_ITO[0], ms=4, label="trial")
    ax.step(number, np.maximum.accumulate(value), where="post", color=OKABE_ITO[1],
            label="best so far")
    default = trials["default"].to_numpy(dtype=bool)
    if default.any():
        ax.plot(number[default], value[default], "s", mfc="none", color="#000000", ms=8,
                label="default gains")
    ax.set_xlabel("trial")
    ax.set_ylabel("score (success rate + capped RMS term)")
    handles, labels = ax.get_legend_handles_labels()
    header(fig, title, "score on the training draws; higher is better", handles=handles,
           labels=labels)
    return fig


@styled
def importance_figure(importances: dict[str, float], title: str):
    """One bar per tuned key (empty: a note that there were too few trials)."""
    fig = new_figure((7.2, 1.8 + 0.32 * max(len(importances), 3)))
    ax = fig.add_subplot(1, 1, 1)
    if importances:
        keys = list(importances)[::-1]
        ax.barh(keys, [importances[k] for k in keys], color=OKABE_ITO[2])
        ax.set_xlabel("importance (share of the score's variance)")
    else:
        ax.text(0.5, 0.5, "too few finished trials for importances", ha="center",
                va="center", transform=ax.transAxes)
        ax.set_axis_off()
    header(fig, title, "which keys moved the training score")
    return fig


def write_tune_figures(trials: pd.DataFrame, importances: dict[str, float], label: str,
                       out_dir: Path, formats=("png",)) -> list[Path]:
    written = save_figure(history_figure(trials, f"Optimisation history: {label}"),
                          out_dir / "history", formats)
    written += save_figure(importance_figure(importances, f"Parameter importances: {label}"),
                           out_dir / "importances", formats)
    return written
