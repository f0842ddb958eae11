"""The leaderboard of a Monte Carlo field study: per controller and cell the success rate with
its Wilson interval, the median of each outcome measure with a bootstrap interval, the paired
differences against a reference controller, and the ranking.

The input is the study's runs table (``runs.parquet``), one row per run: ``controller``,
``axis`` and ``condition`` (the cell), ``level`` (the level's number, or NaN), ``draw`` (the
repetition, the pairing key within a cell), ``status``, ``success`` and the measures of
:data:`MEASURES` (NaN where a run diverged). Repetition ``r`` of every controller in a cell
uses the same random draw, so two controllers are compared draw by draw: the paired
difference of a measure is the median over the draws of (controller − reference), taken over
the draws where both values are finite. It is not the difference of the two medians. For the
success, the paired difference is the difference of the success rates over the paired draws,
with the discordant draws counted each way (``wins``: the controller succeeds where the
reference fails; ``losses``: the opposite) and McNemar's exact p-value on them. Every function
that reports paired numbers calls :func:`check_paired` first: a table whose draws differ between
the controllers of a cell is refused, not reported as paired.

Ranking (:func:`rank`, within each cell of the table):

1. the higher success rate ranks first;
2. at equal success rate, the lower median payload RMS error (``payload_rms_m_median``) ranks
   first, and a NaN median (no run completed) ranks after every number;
3. rows equal in both keys share a rank (competition ranking: 1, 2, 2, 4); the controller's
   name orders them in the table and does not separate them.

The order by success rate is an order of point estimates: at a few dozen draws per cell the
Wilson intervals of close rates overlap, and the order alone does not say that one controller
succeeds more often than the other. The ``tier`` column says which differences the intervals
resolve: in rank order, a row opens a new tier when its Wilson interval lies wholly below the
interval of the first row of the current tier (its high end below that row's low end). Rows of
one tier are not told apart by their success rates at the study's confidence.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy.stats import binomtest

from quadpayload.sim.names import TUNED_SUFFIX, untuned
from quadpayload.sim.outcomes import MEASURES as OUTCOME_MEASURES
from quadpayload.study.field.intervals import RESAMPLES, median_interval, wilson_interval

MEASURES = tuple(OUTCOME_MEASURES)
CELL = ("axis", "condition")
PAIR_KEY = ("axis", "condition", "draw")
RANK_KEYS = ("success_rate", "payload_rms_m_median")
COMPLETED = "completed"
SUCCESS = "success"


def _require(table: pd.DataFrame, columns: Sequence[str], what: str = "runs table") -> None:
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ValueError(f"the {what} lacks the columns {missing}")


def _cell_name(axis: str, condition: str) -> str:
    return f"cell axis={axis!r} condition={condition!r}"


def check_paired(runs: pd.DataFrame) -> None:
    """Refuse a runs table whose draws are not paired: in every cell, each controller has each
    draw at most once and every controller has the same set of draws. The ValueError names the
    first cell that breaks this and the draws each controller lacks."""
    _require(runs, ("controller", *PAIR_KEY))
    repeated = runs.duplicated(["controller", *PAIR_KEY])
    if repeated.any():
        row = runs[repeated].iloc[0]
        raise ValueError(f"{_cell_name(row['axis'], row['condition'])}: controller "
                         f"{row['controller']!r} has draw {row['draw']} more than once")
    for (axis, condition), cell in runs.groupby(list(CELL), sort=False):
        draws = {c: set(g.tolist()) for c, g in cell.groupby("controller", sort=False)["draw"]}
        every = set().union(*draws.values())
        lacking = {c: sorted(every - own) for c, own in draws.items() if own != every}
        if lacking:
            said = "; ".join(f"{c} lacks draws {d[:5]}{' ...' if len(d) > 5 else ''}"
                             for c, d in lacking.items())
            raise ValueError(f"{_cell_name(axis, condition)} is not paired: the draws differ "
                             f"between its controllers ({said})")


def _groups(table: pd.DataFrame, keys: Sequence[str]):
    """(key values, rows) per group in order of first appearance; one group without keys."""
    if not keys:
        yield (), table
        return
    for key, rows in table.groupby(list(keys), sort=False):
        yield (key if isinstance(key, tuple) else (key,)), rows


def paired_differences(runs: pd.DataFrame, reference: str, measure: str, *,
                       by: Sequence[str] = CELL, confidence: float = 0.95,
                       resamples: int = RESAMPLES, seed: int = 0) -> pd.DataFrame:
    """Per controller other than ``reference`` and group of ``by`` (the cell by default; ``()``
    pools every cell): the paired difference of ``measure`` (controller − reference), pairing
    runs by (axis, condition, draw).

    For a continuous measure the columns are ``pairs`` (draws where both values are finite),
    ``median``, ``low`` and ``high`` (the median of the differences and its bootstrap interval).
    For ``measure="success"`` they are ``pairs`` (paired draws), ``rate_diff`` (the difference of
    the success rates over them), ``wins``, ``losses`` and ``mcnemar_p``.
    """
    check_paired(runs)
    _require(runs, ("controller", measure, *by))
    if reference not in set(runs["controller"]):
        raise ValueError(f"the reference controller {reference!r} has no runs; the controllers "
                         f"are {sorted(set(runs['controller']))}")
    key = list(PAIR_KEY)
    base = runs.loc[runs["controller"] == reference, [*key, measure]].set_index(key)[measure]
    rows = []
    others = runs[runs["controller"] != reference]
    for (controller, *group), own in _groups(others, ["controller", *by]):
        joined = pd.concat([own.set_index(key)[measure], base], axis=1, keys=["own", "ref"],
                           join="inner")
        row = {"controller": controller, **dict(zip(by, group, strict=True))}
        if measure == SUCCESS:
            mine, theirs = joined["own"].astype(bool), joined["ref"].astype(bool)
            wins, losses = int((mine & ~theirs).sum()), int((~mine & theirs).sum())
            row.update(pairs=len(joined),
                       rate_diff=float(mine.mean() - theirs.mean()) if len(joined) else np.nan,
                       wins=wins, losses=losses,
                       mcnemar_p=(binomtest(wins, wins + losses).pvalue if wins + losses
                                  else 1.0))
        else:
            both = joined.astype(float)
            both = both[np.isfinite(both).all(axis=1)]
            median, low, high = median_interval((both["own"] - both["ref"]).to_numpy(),
                                                confidence, resamples=resamples, seed=seed)
            row.update(pairs=len(both), median=median, low=low, high=high)
        rows.append(row)
    columns = ["pairs", "rate_diff", "wins", "losses", "mcnemar_p"] if measure == SUCCESS \
        else ["pairs", "median", "low", "high"]
    return pd.DataFrame(rows, columns=["controller", *by, *columns])


def _level(rows: pd.DataFrame) -> float:
    levels = rows["level"].dropna().unique()
    if len(levels) > 1:
        raise ValueError(f"{_cell_name(rows['axis'].iloc[0], rows['condition'].iloc[0])} has "
                         f"several levels {sorted(levels)}")
    return float(levels[0]) if len(levels) else np.nan


def _summary(runs: pd.DataFrame, by: Sequence[str], reference: str | None,
             measures: Sequence[str], confidence: float, resamples: int,
             seed: int) -> pd.DataFrame:
    _require(runs, ("controller", "status", SUCCESS, *PAIR_KEY, *measures))
    if runs.empty:
        raise ValueError("the runs table has no runs")
    check_paired(runs)
    rows = []
    for (controller, *group), own in _groups(runs, ["controller", *by]):
        n, successes = len(own), int(own[SUCCESS].astype(bool).sum())
        low, high = wilson_interval(successes, n, confidence)
        row = {"controller": controller, **dict(zip(by, group, strict=True))}
        if list(by) == list(CELL):
            row["level"] = _level(own) if "level" in own.columns else np.nan
        row.update(runs=n, completed=int((own["status"] == COMPLETED).sum()),
                   successes=successes, success_rate=successes / n,
                   success_low=low, success_high=high)
        for measure in measures:
            median, low, high = median_interval(own[measure].to_numpy(), confidence,
                                                resamples=resamples, seed=seed)
            row.update({f"{measure}_median": median, f"{measure}_low": low,
                        f"{measure}_high": high})
        rows.append(row)
    table = pd.DataFrame(rows)
    if reference is None:
        return table
    on = ["controller", *by]
    success = paired_differences(runs, reference, SUCCESS, by=by)
    table = table.merge(success.rename(columns={
        "pairs": "success_pairs", "rate_diff": "success_diff", "wins": "success_wins",
        "losses": "success_losses", "mcnemar_p": "success_mcnemar_p"}), on=on, how="left")
    for measure in measures:
        diff = paired_differences(runs, reference, measure, by=by, confidence=confidence,
                                  resamples=resamples, seed=seed)
        table = table.merge(diff.rename(columns={
            "pairs": f"{measure}_pairs", "median": f"{measure}_diff",
            "low": f"{measure}_diff_low", "high": f"{measure}_diff_high"}), on=on, how="left")
    # each measure's columns side by side: its own numbers, then its differences
    blocks = [[f"{m}_{part}" for part in ("median", "low", "high", "diff", "diff_low",
                                          "diff_high", "pairs")] for m in measures]
    rest = [c for c in table.columns if not any(c in block for block in blocks)]
    return table[rest + [c for block in blocks for c in block]]


def leaderboard(runs: pd.DataFrame, reference: str | None = None,
                measures: Sequence[str] = MEASURES, *, confidence: float = 0.95,
                resamples: int = RESAMPLES, seed: int = 0) -> pd.DataFrame:
    """One row per controller and cell (axis, condition), cells and controllers in the order
    of their first run: ``level``, ``runs``, ``completed``, ``successes``, ``success_rate`` with
    ``success_low``/``success_high`` (Wilson), per measure ``<measure>_median`` with
    ``_low``/``_high`` (bootstrap over the finite values). With a ``reference`` controller also
    the paired differences against it: ``success_diff``, ``success_wins``, ``success_losses``,
    ``success_pairs``, ``success_mcnemar_p`` and per measure ``<measure>_diff`` with
    ``_diff_low``/``_diff_high`` and ``<measure>_pairs`` (NaN on the reference's own rows).
    Unranked: :func:`rank` orders it."""
    return _summary(runs, CELL, reference, measures, confidence, resamples, seed)


def overall(runs: pd.DataFrame, reference: str | None = None,
            measures: Sequence[str] = MEASURES, *, confidence: float = 0.95,
            resamples: int = RESAMPLES, seed: int = 0) -> pd.DataFrame:
    """The leaderboard's columns with every cell pooled: one row per controller. Paired
    differences still pair runs by (axis, condition, draw)."""
    return _summary(runs, (), reference, measures, confidence, resamples, seed)


def by_axis(runs: pd.DataFrame, axis: str, reference: str | None = None,
            measures: Sequence[str] = MEASURES, *, confidence: float = 0.95,
            resamples: int = RESAMPLES, seed: int = 0) -> pd.DataFrame:
    """The leaderboard of the cells on one ``axis``, ordered by ``level`` (NaN last, then the
    conditions in order of their first run): the rows of a degradation curve."""
    _require(runs, ("axis",))
    chosen = runs[runs["axis"] == axis]
    if chosen.empty:
        raise ValueError(f"no runs on the axis {axis!r}; the axes are "
                         f"{list(dict.fromkeys(runs['axis']))}")
    table = _summary(chosen, CELL, reference, measures, confidence, resamples, seed)
    return table.sort_values("level", na_position="last", kind="stable").reset_index(drop=True)


def rank(table: pd.DataFrame, within: Sequence[str] | None = None) -> pd.DataFrame:
    """The table ordered by the module's ranking rules within each group of ``within`` (the
    cell columns the table has, by default; groups in order of first appearance), with a
    ``rank`` column (1 = best; equal keys share a rank) and a ``tier`` column (rows whose
    Wilson intervals the rules do not separate share a tier; 1 = best)."""
    within = [c for c in CELL if c in table.columns] if within is None else list(within)
    _require(table, ("controller", *RANK_KEYS, "success_low", "success_high", *within),
             what="table to rank")
    ranked = []
    for _, rows in _groups(table, within):
        rows = rows.sort_values(["success_rate", "payload_rms_m_median", "controller"],
                                ascending=[False, True, True], na_position="last",
                                kind="stable")
        keys = rows[list(RANK_KEYS)].to_numpy(dtype=float)
        ranks, tiers, leader = [], [], 0
        for i, row in enumerate(keys):
            same = i > 0 and all(a == b or (np.isnan(a) and np.isnan(b))
                                 for a, b in zip(row, keys[i - 1], strict=True))
            ranks.append(ranks[-1] if same else i + 1)
            if i == 0 or rows["success_high"].iloc[i] < rows["success_low"].iloc[leader]:
                leader = i
                tiers.append(tiers[-1] + 1 if tiers else 1)
            else:
                tiers.append(tiers[-1])
        ranked.append(rows.assign(rank=ranks, tier=tiers))
    if not ranked:
        return table.assign(rank=pd.Series(dtype=int), tier=pd.Series(dtype=int))
    return pd.concat(ranked).reset_index(drop=True)


def gains_comparison(runs: pd.DataFrame, overall: pd.DataFrame) -> pd.DataFrame:
    """Per contestant that ran with both gain sets (``X`` and ``X (tuned)``, plan.with_gains),
    in the order of the tuned one's rank in the ranked ``overall`` table: each one's successes
    with its Wilson interval, the paired success difference tuned − default over every cell
    (``success_diff``, ``wins``, ``losses``, ``mcnemar_p``), the paired median difference of
    the payload RMS with its interval, and ``not_worse``: the tuned success rate is at least
    the default's minus the half-width of the default's Wilson interval. Empty when no
    contestant ran with both."""
    ranked = overall.set_index("controller")
    rows = []
    for tuned in ranked.index:
        default = untuned(tuned)
        if not tuned.endswith(TUNED_SUFFIX) or default not in ranked.index:
            continue
        pair = runs[runs["controller"].isin([default, tuned])]
        success = paired_differences(pair, default, SUCCESS, by=()).iloc[0]
        rms = paired_differences(pair, default, "payload_rms_m", by=()).iloc[0]
        t, d = ranked.loc[tuned], ranked.loc[default]
        row = {"controller": default, "tuned_rank": int(t["rank"]),
               "default_rank": int(d["rank"])}
        for name, r in (("tuned", t), ("default", d)):
            row.update({f"{name}_successes": int(r["successes"]), f"{name}_runs": int(r["runs"]),
                        f"{name}_rate": r["success_rate"], f"{name}_low": r["success_low"],
                        f"{name}_high": r["success_high"],
                        f"{name}_payload_rms_m_median": r["payload_rms_m_median"]})
        row.update(pairs=int(success["pairs"]), success_diff=success["rate_diff"],
                   wins=int(success["wins"]), losses=int(success["losses"]),
                   mcnemar_p=success["mcnemar_p"], payload_rms_m_diff=rms["median"],
                   payload_rms_m_diff_low=rms["low"], payload_rms_m_diff_high=rms["high"],
                   not_worse=bool(t["success_rate"] >= d["success_rate"]
                                  - (d["success_high"] - d["success_low"]) / 2))
        rows.append(row)
    return pd.DataFrame(rows)


def headline(overall: pd.DataFrame) -> pd.DataFrame:
    """The ranked ``overall`` table with one row per contestant: its tuned row where it ran
    with both gain sets, else its only row; ranked again among themselves."""
    labels = set(overall["controller"])
    keep = [c + TUNED_SUFFIX not in labels for c in overall["controller"]]
    return rank(overall[keep].drop(columns=["rank", "tier"]), within=())
