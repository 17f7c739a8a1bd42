"""Stops' helpers: the lazily made cleared masks, and the windowed search for spare robots' cells."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sweepopt.sweep.stops import ClearedMasks, _behind


def _behind_whole_map(cleared, component, line, mid, extra, taken):
    """The reference: every cell of the map ranked (cleared first), the first ``extra`` not taken."""
    rr, cc = np.nonzero(cleared)
    r2, c2 = np.nonzero(component & ~cleared)
    dist = np.concatenate([np.abs(rr - line) * 2 + np.abs(cc - mid), np.abs(r2 - line) * 2 + np.abs(c2 - mid) + 1e6])
    cells = list(zip(np.concatenate([rr, r2]).tolist(), np.concatenate([cc, c2]).tolist()))
    out = [cells[i] for i in np.argsort(dist, kind="stable") if cells[i] not in taken]
    return out[:extra]


@settings(max_examples=150, deadline=None)
@given(h=st.integers(1, 40), w=st.integers(1, 70), seed=st.integers(0, 10**6), extra=st.integers(1, 12),
       density=st.floats(0.0, 1.0))
def test_the_window_finds_what_the_whole_map_finds(h, w, seed, extra, density):
    rng = np.random.default_rng(seed)
    cleared = rng.random((h, w)) < density * 0.3
    component = cleared | (rng.random((h, w)) < 0.5)
    line = int(rng.integers(0, h))
    mid = float(rng.integers(0, 2 * w)) / 2
    taken = {(int(r), int(c)) for r, c in zip(*np.nonzero(cleared)) if rng.random() < 0.3}
    assert _behind(cleared, component, line, mid, extra, set(taken)) == \
        _behind_whole_map(cleared, component, line, mid, extra, taken)


def test_nearest_cleared_cells_first_then_the_rest_of_the_swept_area():
    cleared = np.zeros((30, 30), dtype=bool)
    cleared[0:5, :] = True  # the first five rows are behind the line
    component = np.ones((30, 30), dtype=bool)
    # line 5, centre column 10: row 4 (distance 2) columns 10, then 9 and 11 (3), ...
    assert _behind(cleared, component, 5, 10.0, 3, set()) == [(4, 10), (4, 9), (4, 11)]
    assert _behind(cleared, component, 5, 10.0, 2, {(4, 10)}) == [(4, 9), (4, 11)]
    # more robots than cleared cells: the others stand on the nearest cells still ahead
    small = np.zeros((30, 30), dtype=bool)
    small[0, 0] = True
    assert _behind(small, component, 5, 0.0, 2, set()) == [(0, 0), (5, 0)]


def test_cleared_masks_are_the_cells_cleared_by_each_wave():
    first = np.array([0, 2, 1, 3, 3])  # 3: never cleared (three waves)
    m = ClearedMasks(first, 3)
    assert len(m) == 3
    assert m[0].tolist() == [True, False, False, False, False]
    assert m[-1].tolist() == [True, True, True, False, False] and m[2].tolist() == m[-1].tolist()
    assert [x.sum() for x in m[:-1]] == [1, 2]
    with pytest.raises(IndexError):
        m[3]
