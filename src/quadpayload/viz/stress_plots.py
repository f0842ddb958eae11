"""The figure of a stress test's table (``study.stress.files.stress_table``: one row per
controller and condition with ``verdict``, ``level``, ``bracket_low``, ``bracket_high``,
``lo``, ``hi``, ``unit``): one panel per condition, a horizontal bar per controller from the
range's low end to the level found, the bracket [last passed, first failed] as its error bar.
A controller that fails at the low end has no bar and a hollow marker there; one that passes at
the high end a bar to it marked "≥". A range of two decades or more (the noise scale) is drawn
on a log axis. Colour per controller as in the field study's figures
(``field_plots.controller_styles``). Matplotlib without pyplot, as in ``style``."""

from __future__ import annotations

import math

import pandas as pd
from matplotlib.figure import Figure

from quadpayload.viz.field_plots import controller_styles, spans_decades
from quadpayload.viz.style import header, panel_figure, styled


@styled
def stress_figure(table: pd.DataFrame) -> Figure:
    names = list(dict.fromkeys(table["controller"]))
    conditions = list(dict.fromkeys(table["condition"]))
    styles = controller_styles(names)
    cols = 2 if len(conditions) > 1 else 1     # conditions side by side, the labels once a row
    rows = math.ceil(len(conditions) / cols)
    fig, axes = panel_figure(rows, cols, width=4.2 + 3.6 * cols,
                             row_height=0.6 + 0.16 * len(names), sharex=False)
    for ax in axes.flat[len(conditions):]:
        ax.set_visible(False)
    for n, (ax, condition) in enumerate(zip(axes.flat[:len(conditions)], conditions,
                                            strict=True)):
        own = table[table["condition"] == condition].set_index("controller")
        lo, hi, unit = (own.iloc[0][k] for k in ("lo", "hi", "unit"))
        for i, label in enumerate(names):
            row, color = own.loc[label], styles[label]["color"]
            if row["verdict"] == "below":
                ax.plot([lo], [i], marker="o", mfc="white", mec=color, ms=5, ls="none")
                ax.annotate(f"< {lo:g}", (lo, i), xytext=(6, 0), textcoords="offset points",
                            va="center", fontsize=6.5, color="#444444")
                continue
            level = row["level"]
            low = level - row["bracket_low"] if not math.isnan(row["bracket_low"]) else 0.0
            high = row["bracket_high"] - level if not math.isnan(row["bracket_high"]) else 0.0
            ax.barh(i, level - lo, left=lo, height=0.6, color=color, alpha=0.85,
                    xerr=[[low], [high]], error_kw={"ecolor": "#222222", "capsize": 2,
                                                    "lw": 0.8})
            if row["verdict"] == "above":
                ax.annotate("≥", (hi, i), xytext=(4, 0), textcoords="offset points",
                            va="center", fontsize=7, color="#222222")
        ax.set_yticks(range(len(names)), names if n % cols == 0 else [], fontsize=6.5)
        ax.invert_yaxis()
        if spans_decades([lo, hi]):     # a log-scale condition (the noise scale)
            ax.set_xscale("log")
            ax.set_xlim(lo, hi * 1.3)
        else:
            ax.set_xlim(lo, hi + 0.04 * (hi - lo))
        suffix = "" if unit in ("1", "x") else f" [{unit}]"
        ax.set_title(f"{condition}{suffix}", loc="left", fontsize=8, pad=2)
        ax.grid(axis="y", visible=False)
    fig.subplots_adjust(left=1.9 / fig.get_figwidth(), hspace=0.45, wspace=0.08)
    header(fig, "stress test: the largest level at which each controller still succeeds",
           "bar: level with a success rate of at least 50 % of the paired draws; error bar: "
           "the bracket [last level passed, first level failed]; hollow marker: fails at the "
           "range's low end")
    return fig
