"""The executor's fast step (spread_lost) is the checker's rule (spread), exactly."""

import numpy as np
from hypothesis import given, settings, strategies as st

from sweepopt import GridMap, Sensor
from sweepopt.check.contamination import spread, spread_lost
from sweepopt.sensor import footprints


@settings(max_examples=60, derandomize=True, deadline=None)
@given(seed=st.integers(0, 10_000), density=st.floats(0.0, 0.35), radius=st.integers(1, 2))
def test_spread_lost_equals_spread(seed, density, radius):
    rng = np.random.default_rng(seed)
    h, w = 12, 14
    obstacles = rng.random((h, w)) < density
    grid = GridMap(obstacles)
    free_cells = np.argwhere(grid.free)
    if len(free_cells) < 4:
        return
    fp = footprints(grid, Sensor(radius))
    free = grid.free.ravel()
    n = 3
    pos = [tuple(free_cells[i]) for i in rng.choice(len(free_cells), n, replace=False)]

    def seen_of(cells):
        s = np.zeros(h * w, bool)
        for c in cells:
            s[fp.footprint(c)] = True
        return s

    c = free & ~seen_of(pos)
    for _ in range(15):  # a random walk, checked step by step
        nxt = []
        for r, k in pos:
            moves = [(r, k)] + [(r + dr, k + dc) for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))
                                if 0 <= r + dr < h and 0 <= k + dc < w and grid.free[r + dr, k + dc]]
            nxt.append(moves[rng.integers(len(moves))])
        s0, s1 = seen_of(pos), seen_of(nxt)
        lost = np.concatenate([fp.footprint(p) for p in pos])
        expected = spread(free, (h, w), c, s0, s1)
        assert np.array_equal(spread_lost(free, (h, w), c, s0, s1, lost), expected)
        c, pos = expected, nxt
