"""The nearest-neighbour search of the metrics (sim/neighbours.py) against the brute force over
all pairs: the same distances bit for bit, for a few quads and for many (the k-d tree's
candidates kept over samples), quads that drift slowly or fast, tied neighbours, quads at one
point, and windows of samples; and the candidates of a slow formation are reused, not searched
again at every sample."""

from __future__ import annotations

import numpy as np
import pytest

from quadpayload.sim import neighbours
from quadpayload.sim.neighbours import all_others, nearest_distances, per_sample


def brute_force(positions: np.ndarray) -> np.ndarray:
    """(T, N) each quad's nearest distance at each sample, over all pairs: |p_j - p_i|."""
    diff = positions[:, None, :, :] - positions[:, :, None, :]     # [t, i, j] = p_j - p_i
    dist = np.sqrt((diff**2).sum(-1))
    n = positions.shape[1]
    dist[:, np.arange(n), np.arange(n)] = np.inf
    return dist.min(axis=2)


def ring_walk(n: int, n_t: int, step: float, seed: int) -> np.ndarray:
    """(T, N, 3) [m]: a ring of radius 2 m flying a common path, each quad on a random walk of
    ``step`` ring spacings per sample."""
    rng = np.random.default_rng(seed)
    a = 2.0 * np.pi * np.arange(n) / n
    base = np.stack([2.0 * np.cos(a), 2.0 * np.sin(a), np.zeros(n)], axis=1)
    t = np.arange(n_t)[:, None] * 0.01
    path = np.concatenate([t, 0.5 * t, 8.0 * np.sin(t)], axis=1)
    walk = np.cumsum(rng.standard_normal((n_t, n, 3)), axis=0) * step * (4.0 * np.pi / n)
    return base[None] + path[:, None, :] + walk


def per_sample_array(positions: np.ndarray, **kwargs) -> np.ndarray:
    rows = np.full(positions.shape[:2], np.nan)
    seen = 0
    for start, d in per_sample(positions, **kwargs):
        assert start == seen                 # in order, every sample once
        rows[start:start + len(d)] = d
        seen += len(d)
    assert seen == positions.shape[0]
    return rows


@pytest.mark.parametrize(("n", "n_t", "step"), [(2, 30, 0.1), (5, 40, 0.3), (64, 20, 0.1),
                                                 (65, 20, 0.1), (200, 60, 0.01),
                                                 (200, 60, 0.3), (300, 25, 3.0)])
def test_the_distances_are_the_brute_force_ones_bit_for_bit(n, n_t, step):
    p = ring_walk(n, n_t, step, seed=n)
    want = brute_force(p)
    np.testing.assert_array_equal(per_sample_array(p), want)
    # small blocks of samples: the same
    np.testing.assert_array_equal(per_sample_array(p, max_elements=n), want)


@pytest.mark.parametrize(("n", "chunk"), [(5, 12), (200, 40)])
def test_small_operations_give_the_same_distances(n, chunk, monkeypatch):
    # operations on a few candidates at a time: blocks of samples and of quads
    monkeypatch.setattr(neighbours, "CHUNK", chunk)
    p = ring_walk(n, 30, 0.1, seed=n)
    np.testing.assert_array_equal(per_sample_array(p), brute_force(p))


def test_the_windows_take_the_minimum_over_their_samples():
    p = ring_walk(120, 50, 0.2, seed=3)
    want = brute_force(p)
    masks = [np.ones(50, bool), np.arange(50) >= 20, np.arange(50) % 7 == 0, np.zeros(50, bool)]
    got = nearest_distances(p, masks)
    for mask, g in zip(masks[:3], got, strict=False):
        np.testing.assert_array_equal(g, want[mask].min(axis=0))
    assert np.isinf(got[3]).all()            # a window without samples
    assert np.isinf(nearest_distances(p[:, :1], masks[:1])[0]).all()   # one quad: no pair


def test_twelve_tied_neighbours_are_all_candidates():
    # a face-centred cubic lattice: each inner point has 12 neighbours at one distance, more
    # than the first 8 candidates, so the search must take more
    k = np.arange(5)
    cubic = np.stack(np.meshgrid(k, k, k, indexing="ij"), axis=-1).reshape(-1, 3).astype(float)
    fcc = np.concatenate([cubic + offset for offset in
                          ([0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5])])
    p = np.stack([fcc, fcc * 1.001 + 0.2])
    np.testing.assert_array_equal(per_sample_array(p), brute_force(p))


def test_quads_at_one_point_are_at_distance_zero():
    # 40 of 100 quads at one point: more than any candidate list holds at a tied distance
    rng = np.random.default_rng(7)
    p = rng.uniform(-10.0, 10.0, (3, 100, 3))
    p[:, 60:] = [1.0, 2.0, 3.0]
    got = per_sample_array(p)
    want = brute_force(p)
    assert (got[:, 60:] == 0.0).all()
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=0.0)


def test_a_slow_formation_reuses_its_candidates(monkeypatch):
    calls = []
    reference = neighbours._reference

    def counted(p):
        calls.append(1)
        return reference(p)

    monkeypatch.setattr(neighbours, "_reference", counted)
    p = ring_walk(1000, 200, 0.01, seed=1)
    per_sample_array(p)
    assert 1 <= len(calls) <= 20             # 200 samples, a reference every ten or more


def test_all_others_leaves_out_each_quad_itself():
    np.testing.assert_array_equal(all_others(3), [[1, 2], [0, 2], [0, 1]])
    assert all_others(2).tolist() == [[1], [0]]
