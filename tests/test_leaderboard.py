"""The statistics of a field study's leaderboard on constructed runs tables (no simulation):
the Wilson interval against hand-computed values, the bootstrap median interval, the paired
differences, the check that a table's draws are paired, and the ranking rules."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadpayload.study.field.intervals import median_interval, wilson_interval
from quadpayload.study.field.leaderboard import (
    MEASURES,
    by_axis,
    check_paired,
    leaderboard,
    overall,
    paired_differences,
    rank,
)

NAN = float("nan")


def _runs(cells: dict[tuple[str, str, float], dict[str, list]], **extra: dict) -> pd.DataFrame:
    """A runs table: per cell (axis, condition, level) and controller, a list of
    (success, payload_rms_m) per draw, draw = position; the other measures are the RMS
    times 2 (NaN where it is NaN); status follows success."""
    rows = []
    for (axis, condition, level), per_controller in cells.items():
        for controller, draws in per_controller.items():
            for draw, (success, rms) in enumerate(draws):
                row = {"controller": controller, "axis": axis, "condition": condition,
                       "level": level, "draw": draw,
                       "status": "completed" if success else "diverged", "success": success}
                row.update({m: 2.0 * rms for m in MEASURES})
                row["payload_rms_m"] = rms
                rows.append(row)
    return pd.DataFrame(rows)


# --- Wilson interval ---------------------------------------------------------------------

# Wilson (1927); Brown, Cai & DasGupta (2001), eq. 4:
#   (k + z^2/2)/(n + z^2) +- z sqrt(n)/(n + z^2) * sqrt(p(1-p) + z^2/(4n)),  z = 1.959964
# 0 of 20:  centre = 1.920729/23.841459 = 0.080563, half = 1.959964*4.472136/23.841459
#           * sqrt(0.048018) = 0.080563        -> (0, 0.1611)
# 10 of 20: centre = 0.5, half = 0.367642 * sqrt(0.25 + 0.048018) = 0.200702 -> (0.2993, 0.7007)
# 20 of 20: the mirror of 0 of 20              -> (0.8389, 1)
@pytest.mark.parametrize("k, low, high", [(0, 0.0, 0.1611), (10, 0.2993, 0.7007),
                                          (20, 0.8389, 1.0)])
def test_wilson_interval_matches_the_hand_computed_values(k, low, high):
    got = wilson_interval(k, 20)
    assert got == pytest.approx((low, high), abs=5e-5)


def test_wilson_interval_ends_are_exact_at_none_and_all():
    assert wilson_interval(0, 7)[0] == 0.0 and wilson_interval(7, 7)[1] == 1.0


def test_wilson_interval_of_no_trials_is_nan_and_bad_counts_are_refused():
    assert all(math.isnan(x) for x in wilson_interval(0, 0))
    for k, n in [(3, 2), (-1, 5), (0, -1)]:
        with pytest.raises(ValueError, match="successes"):
            wilson_interval(k, n)
    with pytest.raises(ValueError, match="confidence"):
        wilson_interval(1, 2, confidence=1.0)


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 1000).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_wilson_interval_contains_the_rate_inside_zero_one(case):
    k, n = case
    low, high = wilson_interval(k, n)
    assert 0.0 <= low <= k / n <= high <= 1.0
    # mirror symmetry: the interval of the failures is the interval of the successes, flipped
    flipped = wilson_interval(n - k, n)
    assert (low, high) == pytest.approx((1.0 - flipped[1], 1.0 - flipped[0]), abs=1e-12)


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 200).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))),
       st.integers(2, 5))
def test_wilson_interval_shrinks_with_n_at_a_fixed_rate(case, factor):
    k, n = case
    low, high = wilson_interval(k, n)
    low_more, high_more = wilson_interval(factor * k, factor * n)
    assert high_more - low_more < high - low


def test_wilson_interval_widens_with_the_confidence():
    assert (wilson_interval(7, 20, 0.99)[1] - wilson_interval(7, 20, 0.99)[0]
            > wilson_interval(7, 20, 0.9)[1] - wilson_interval(7, 20, 0.9)[0])


# --- bootstrap median interval -----------------------------------------------------------

def test_median_interval_is_deterministic_and_drops_nan():
    values = np.random.default_rng(3).normal(size=40)
    first = median_interval(values, seed=11)
    assert median_interval(values, seed=11) == first
    assert median_interval(np.append(values, [NAN, np.inf]), seed=11) == first
    # the seed chooses the resamples: with few of them the ends move from seed to seed
    assert len({median_interval(values, resamples=9, seed=s) for s in range(10)}) > 1
    median, low, high = first
    assert median == np.median(values) and low < median < high


def test_median_interval_of_fewer_than_two_values():
    assert median_interval([2.5, NAN])[0] == 2.5
    assert all(math.isnan(x) for x in median_interval([2.5, NAN])[1:])
    assert all(math.isnan(x) for x in median_interval([NAN]))
    assert median_interval([4.0, 4.0, 4.0]) == (4.0, 4.0, 4.0)


def test_median_interval_width_matches_the_asymptotic_one():
    # the sample median of n normal values has the standard error sqrt(pi/2) sigma / sqrt(n)
    # (the asymptotic variance 1/(4 n f(m)^2), f(m) = 1/(sigma sqrt(2 pi))): 0.06267 at
    # n = 400, sigma = 1, so the 95 % interval is about 2 * 1.96 * 0.06267 = 0.2457 wide
    values = np.random.default_rng(5).normal(size=400)
    _, low, high = median_interval(values, seed=0)
    assert high - low == pytest.approx(0.2457, rel=0.25)
    assert low < 0.0 < high


# --- pairing -----------------------------------------------------------------------------

A = [(True, 1.0), (True, 2.0), (False, 3.0), (False, 10.0), (True, 20.0)]
B = [(True, 2.0), (False, 3.0), (True, 4.0), (True, 0.0), (True, 0.0)]


def test_paired_differences_pair_by_draw_not_by_row_order():
    # differences B - A per draw: 1, 1, 1, -10, -20 -> median 1; the difference of the
    # medians would be 2 - 3 = -1
    runs = _runs({("wind", "strong", 8.0): {"A": A, "B": B}})
    shuffled = runs.sample(frac=1.0, random_state=0)
    diff = paired_differences(shuffled, "A", "payload_rms_m", resamples=999)
    assert list(diff["controller"]) == ["B"]
    assert diff.loc[0, "pairs"] == 5 and diff.loc[0, "median"] == 1.0
    assert diff.loc[0, "low"] <= 1.0 <= diff.loc[0, "high"]


def test_paired_differences_use_only_draws_where_both_are_finite():
    b = [(s, r + 1.0) for s, r in A]
    b[2] = (False, NAN)
    runs = _runs({("nominal", "nominal", NAN): {"A": A, "B": b}})
    diff = paired_differences(runs, "A", "payload_rms_m", resamples=999).iloc[0]
    assert diff["pairs"] == 4
    assert (diff["median"], diff["low"], diff["high"]) == (1.0, 1.0, 1.0)


def test_paired_success_counts_the_discordant_draws_each_way():
    # A succeeds on draws 0, 1, 4; B on 0, 2, 3, 4: B wins draws 2 and 3, loses draw 1;
    # McNemar: 2 of 3 discordant draws, two-sided binomial p = 1
    runs = _runs({("wind", "strong", 8.0): {"A": A, "B": B}})
    row = paired_differences(runs, "A", "success").iloc[0]
    assert (row["pairs"], row["wins"], row["losses"]) == (5, 2, 1)
    assert row["rate_diff"] == pytest.approx(0.8 - 0.6)
    assert row["mcnemar_p"] == pytest.approx(1.0)


def test_unpaired_draws_are_refused_naming_the_cell():
    runs = _runs({("nominal", "nominal", NAN): {"A": A, "B": B},
                  ("wind", "strong", 8.0): {"A": A, "B": B[:4]}})
    with pytest.raises(ValueError, match=r"axis='wind' condition='strong'.*B lacks draws \[4\]"):
        check_paired(runs)
    for report in (lambda: paired_differences(runs, "A", "thrust_impulse_ns"),
                   lambda: leaderboard(runs), lambda: overall(runs)):
        with pytest.raises(ValueError, match="not paired"):
            report()


def test_a_draw_run_twice_is_refused():
    runs = _runs({("wind", "strong", 8.0): {"A": A, "B": B}})
    runs = pd.concat([runs, runs.iloc[[3]]])
    with pytest.raises(ValueError, match=r"axis='wind' condition='strong'.*more than once"):
        check_paired(runs)


def test_paired_tables_pass_the_check():
    check_paired(_runs({("wind", "strong", 8.0): {"A": A, "B": B, "C": A}}))


def test_an_unknown_reference_is_refused():
    with pytest.raises(ValueError, match="reference controller 'Z'"):
        paired_differences(_runs({("wind", "strong", 8.0): {"A": A}}), "Z", "thrust_impulse_ns")


# --- the tables --------------------------------------------------------------------------

def _study() -> pd.DataFrame:
    return _runs({("nominal", "nominal", NAN): {"A": A, "B": B},
                  ("wind", "strong", 8.0): {"A": B, "B": A},
                  ("wind", "light", 3.0): {"A": A, "B": A}})


def test_leaderboard_rows_carry_counts_intervals_and_paired_differences():
    table = leaderboard(_study(), reference="A", resamples=999)
    assert list(zip(table["axis"], table["condition"], table["controller"], strict=True)) == [
        ("nominal", "nominal", "A"), ("nominal", "nominal", "B"), ("wind", "strong", "A"),
        ("wind", "strong", "B"), ("wind", "light", "A"), ("wind", "light", "B")]
    row = table.iloc[1]
    assert (row["runs"], row["completed"], row["successes"]) == (5, 4, 4)
    assert (row["success_low"], row["success_high"]) == wilson_interval(4, 5)
    assert row["payload_rms_m_median"] == 2.0
    assert (row["success_wins"], row["success_losses"]) == (2, 1)
    assert row["payload_rms_m_diff"] == 1.0 and row["thrust_impulse_ns_diff"] == 2.0
    assert math.isnan(table.iloc[0]["payload_rms_m_diff"])
    assert table.iloc[5]["payload_rms_m_diff"] == 0.0 and table.iloc[3]["success_diff"] < 0
    assert math.isnan(row["level"]) and table.iloc[3]["level"] == 8.0
    assert leaderboard(_study(), reference="A", resamples=999).equals(table)


def test_overall_pools_every_cell_and_by_axis_orders_by_level():
    pooled = overall(_study(), reference="A", measures=["payload_rms_m"], resamples=999)
    assert list(pooled["controller"]) == ["A", "B"] and list(pooled["runs"]) == [15, 15]
    assert pooled.iloc[1]["success_pairs"] == 15
    wind = by_axis(_study(), "wind", reference="A", measures=["payload_rms_m"], resamples=999)
    assert list(wind["condition"]) == ["light", "light", "strong", "strong"]
    with pytest.raises(ValueError, match="no runs on the axis 'mass'"):
        by_axis(_study(), "mass")


def test_an_empty_table_or_a_missing_measure_is_refused():
    with pytest.raises(ValueError, match="no runs"):
        leaderboard(_study().iloc[:0])
    with pytest.raises(ValueError, match=r"lacks the columns \['thrust_impulse_ns'\]"):
        leaderboard(_study().drop(columns="thrust_impulse_ns"))


def test_a_cell_with_two_levels_is_refused():
    runs = _study()
    runs.loc[runs.index[-1], "level"] = 4.0
    with pytest.raises(ValueError, match="several levels"):
        leaderboard(runs, measures=[])


# --- ranking -----------------------------------------------------------------------------

def _board(rows: list[tuple[str, float, float, float, float]], **cell: str) -> pd.DataFrame:
    return pd.DataFrame([{**cell, "controller": c, "success_rate": r, "success_low": lo,
                          "success_high": hi, "payload_rms_m_median": m}
                         for c, r, lo, hi, m in rows])


# by hand: delta has the highest rate; the four at 0.9 order by RMS (bravo and echo tie
# exactly: rank 2 both, then alpha 4), charlie and golf have no RMS (NaN last, equal: rank 5
# both); foxtrot's rate is lowest. Tiers: the 0.9 rows' intervals reach delta's low end 0.80,
# foxtrot's high end 0.70 lies below it.
RANKED = [("delta", 1, 1), ("bravo", 2, 1), ("echo", 2, 1), ("alpha", 4, 1),
          ("charlie", 5, 1), ("golf", 5, 1), ("foxtrot", 7, 2)]
BOARD = [("golf", 0.9, 0.75, 0.97, NAN), ("alpha", 0.9, 0.75, 0.97, 0.5),
         ("foxtrot", 0.5, 0.30, 0.70, 0.1), ("echo", 0.9, 0.75, 0.97, 0.3),
         ("charlie", 0.9, 0.75, 0.97, NAN), ("delta", 0.95, 0.80, 0.99, 0.8),
         ("bravo", 0.9, 0.75, 0.97, 0.3)]


def test_rank_follows_the_rules_on_a_table_ordered_by_hand():
    ranked = rank(_board(BOARD))
    assert list(zip(ranked["controller"], ranked["rank"], ranked["tier"], strict=True)) == RANKED


def test_rank_ranks_each_cell_on_its_own():
    table = pd.concat([_board(BOARD[:3], axis="wind", condition="strong"),
                       _board(BOARD, axis="nominal", condition="nominal")])
    ranked = rank(table)
    assert list(ranked["condition"][:3]) == ["strong"] * 3
    assert list(ranked["controller"][:3]) == ["alpha", "golf", "foxtrot"]
    assert list(ranked["rank"][:3]) == [1, 2, 3] and list(ranked["tier"][:3]) == [1, 1, 2]
    assert list(zip(ranked["controller"][3:], ranked["rank"][3:], ranked["tier"][3:],
                    strict=True)) == RANKED


def test_rank_of_a_leaderboard_is_deterministic():
    table = leaderboard(_study(), reference="A", resamples=999)
    ranked = rank(table)
    # nominal: B succeeds 4 of 5, A 3 of 5; strong: the other way round; light: equal runs
    assert list(zip(ranked["condition"], ranked["controller"], ranked["rank"], strict=True)) == [
        ("nominal", "B", 1), ("nominal", "A", 2), ("strong", "A", 1), ("strong", "B", 2),
        ("light", "A", 1), ("light", "B", 1)]
    assert rank(table).equals(ranked)
