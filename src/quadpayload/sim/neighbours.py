"""Each quad's distance to its nearest neighbour at every sample of a run, without an N x N
matrix: for a few quads every other quad is a candidate; for many, a k-d tree at a reference
sample gives each quad its nearest ones, kept as candidates for the samples after it for as long
as they provably hold the nearest (the quads have moved too little against each other), and a
new reference is taken where they may not.

The distances themselves are always |p_j - p_i| in numpy's arithmetic, as the brute force over
all pairs computes them ((dx^2 + dy^2) + dz^2, then the root), so the values do not depend on
the search: the tree only picks the candidates (one exception, see :func:`per_sample`).

The work runs on each coordinate as a contiguous (samples, quads) array and on the candidates
as (K, quads) rows: numpy's loops over a trailing axis of 3 cost many times more.
"""

from __future__ import annotations

import numpy as np

SMALL = 64              # up to this many quads, every other quad is a candidate
NEIGHBOURS = (8, 32)    # candidates per quad taken from a reference sample, tried in turn
MAX_ELEMENTS = 1 << 21  # samples x quads of positions copied at a time: bounds the temporaries
CHUNK = 1 << 17         # candidate distances per numpy operation: about the cache's size
# slack of the proof that the candidates hold the nearest quad: far above the rounding of the
# coordinates (about 1e-16 of them), far below any motion that matters
RELATIVE_SLACK = 1e-9


def nearest_distances(positions: np.ndarray, masks, max_elements: int = MAX_ELEMENTS
                      ) -> list[np.ndarray]:
    """Each quad's smallest distance [m] to any other quad over the samples of each mask.

    positions : (T, N, 3) array, m.
    masks : sequence of (T,) boolean arrays (e.g. the whole run, the time after the transient).
    Returns one (N,) array per mask, infinite for fewer than two quads or a mask without
    samples. Memory: about ``max_elements`` positions at a time, and O(N) per reference.
    """
    n_t, n = positions.shape[:2]
    best = [np.full(n, np.inf) for _ in masks]
    if n < 2:
        return best
    for start, d in per_sample(positions, max_elements):
        for out, mask in zip(best, masks, strict=True):
            m = np.asarray(mask[start:start + len(d)], dtype=bool)
            if m.any():
                np.minimum(out, d[m].min(axis=0), out=out)
    return best


def per_sample(positions: np.ndarray, max_elements: int = MAX_ELEMENTS):
    """Yield ``(start, d)``: the nearest-neighbour distances d (B, N) [m] of samples
    ``start .. start + B - 1`` of positions (T, N, 3) [m], N >= 2, in order, every sample once.

    A sample at which some quad has more than the largest :data:`NEIGHBOURS` quads at nearly
    its nearest distance (a tight cluster) takes its distances from the k-d tree itself, whose
    arithmetic may differ from numpy's in the last bits.
    """
    n_t, n = positions.shape[:2]
    most = max(1, max_elements // n)
    if n <= SMALL:
        cand = all_others(n)
        for start in range(0, n_t, most):
            yield start, candidate_distances(components(positions[start:start + most]), cand)
        return
    t = 0
    while t < n_t:
        ref = _reference(components(positions[t:t + 1]))
        if ref is None:
            yield t, _tree_distances(positions[t])[None]
            t += 1
            continue
        cand, reach, q_ref = ref
        rows = 1
        while t < n_t:
            # grow the block while the candidates hold; a new reference where they may not
            p = components(positions[t:t + rows])
            d = candidate_distances(p, cand)
            ok = _complete(p, q_ref, d, reach)
            good = len(d) if ok.all() else int(np.argmin(ok))
            if good:
                yield t, d[:good]
                t += good
            if good < len(d):
                break
            rows = min(2 * rows, most)


def components(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (B, N, 3) [m] as their x, y, z, each a contiguous (B, N) array."""
    return tuple(np.ascontiguousarray(p[:, :, c]) for c in range(3))


def all_others(n: int) -> np.ndarray:
    """(n, n - 1) indices: row i holds every quad but i, in order."""
    j = np.arange(n - 1)[None, :]
    return j + (j >= np.arange(n)[:, None])


def candidate_distances(p: tuple, cand: np.ndarray) -> np.ndarray:
    """Each quad's smallest distance [m] to its candidates: p the x, y, z (B, N) [m] of
    :func:`components`, cand (N, K) indices; (B, N). The root after the minimum, which it
    leaves unchanged (the root is monotonic and correctly rounded)."""
    n_b, n = p[0].shape
    cols = np.ascontiguousarray(cand.T)          # (K, N)
    out = np.empty((n_b, n))
    quads = max(1, CHUNK // cols.shape[0])
    rows = max(1, CHUNK // cols.size)
    for a in range(0, n, quads):                 # one pass when the candidates fit a chunk
        b = min(n, a + quads)
        c = cols[:, a:b]
        for r in range(0, n_b, rows):
            sq = None
            for x in p:
                x = x[r:r + rows]
                d = x[:, c]                      # (rows, K, quads): p_j
                d -= x[:, None, a:b]             # p_j - p_i
                d *= d
                sq = d if sq is None else np.add(sq, d, out=sq)
            out[r:r + rows, a:b] = np.sqrt(sq.min(axis=1))
    return out


def _reference(p: tuple):
    """At one sample, p the x, y, z (1, N) [m]: each quad's candidates (N, K) (its K nearest by
    a k-d tree), the reach (N,) [m] within which they hold every other quad, and the positions
    about their centroid (x, y, z, each (N,)); None when no K of :data:`NEIGHBOURS` holds the
    nearest of every quad at this sample itself."""
    from scipy.spatial import cKDTree

    q_ref = tuple(x[0] for x in _about_centroid(p))
    q = np.stack(q_ref, axis=1)
    tree = cKDTree(q)
    for k in NEIGHBOURS:
        if k >= len(q) - 1:
            break
        dist, idx = tree.query(q, k=k + 1)
        cand = _drop_self(idx, k)
        reach = dist[:, k]   # every quad strictly closer than the (k+1)-th is a candidate
        if _complete(p, q_ref, candidate_distances(p, cand), reach)[0]:
            return cand, reach, q_ref
    return None


def _drop_self(idx: np.ndarray, k: int) -> np.ndarray:
    """The k of the k + 1 nearest indices (N, k + 1) that are not the quad itself (N, k); a
    quad with more than k others at its own position is not among its results: then the
    farthest result goes."""
    own = idx == np.arange(len(idx))[:, None]
    if own[:, 0].all():      # the usual case: each quad is its own nearest result
        return idx[:, 1:k + 1]
    order = np.argsort(own, axis=1, kind="stable")
    return np.take_along_axis(idx, order, axis=1)[:, :k]


def _complete(p: tuple, q_ref: tuple, d: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """Whether, at each sample of p (x, y, z, each (B, N) [m]), every quad's nearest quad is
    among its candidates (B,): d (B, N) [m] its distance to the nearest candidate, q_ref the
    positions about their centroid at the reference, reach (N,) [m] the candidates' reach
    there.

    The nearest quad j of quad i is no farther than d_i; each has moved by at most m_i and
    max m against the centroid since the reference, so j was within d_i + m_i + max m of i
    there: inside the reach, j is a candidate."""
    moved = sum((x - x0) ** 2 for x, x0 in zip(_about_centroid(p), q_ref, strict=True))
    moved = np.sqrt(moved)
    bound = d + moved + moved.max(axis=1, keepdims=True)
    size = np.max([np.abs(x).max(axis=1) for x in p], axis=0)
    slack = RELATIVE_SLACK * (1.0 + size)[:, None]
    return (bound * (1.0 + RELATIVE_SLACK) + slack < reach).all(axis=1)


def _about_centroid(p: tuple) -> tuple:
    """The x, y, z (B, N) [m] about each sample's centroid: distances do not change with a
    common translation, and the formation's flight is one, so what the quads move against each
    other is what is left. At the reference sample this is the same computation as in
    :func:`_complete`, which then finds it moved by exactly 0."""
    return tuple(x - x.mean(axis=1, keepdims=True) for x in p)


def _tree_distances(p: np.ndarray) -> np.ndarray:
    """Each quad's nearest-neighbour distance (N,) [m] at positions p (N, 3) [m] by a k-d tree
    (its second-nearest point, the first being itself or a quad at its position)."""
    from scipy.spatial import cKDTree

    return cKDTree(p).query(p, k=[2])[0][:, 0]
