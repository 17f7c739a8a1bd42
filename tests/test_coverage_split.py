"""Cutting the closed tour into near-equal parts, sharing robots over regions, travel to the parts."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from sweepopt import GridMap
from sweepopt.coverage.split import (assign_parts, build_paths, equal_cuts, open_part_cells, open_parts,
                                     parts_of, step_costs)
from sweepopt.coverage.stc import allocate

RING = np.array([[0, 0], [0, 1], [0, 2], [0, 3], [1, 3], [1, 2], [1, 1], [1, 0]])  # closed 8-cycle on 2 x 4
G24 = GridMap(np.zeros((2, 4), bool))


# -- known answers ---------------------------------------------------------------------------------
def test_equal_cuts_of_a_ring():
    assert equal_cuts(G24, RING, 1).tolist() == [0]
    assert equal_cuts(G24, RING, 2).tolist() == [0, 4]
    assert equal_cuts(G24, RING, 4).tolist() == [0, 2, 4, 6]
    assert equal_cuts(G24, RING, 8).tolist() == list(range(8))
    assert equal_cuts(G24, RING, 20).tolist() == list(range(8))  # never more parts than cells
    parts = parts_of(RING, equal_cuts(G24, RING, 3))
    assert [len(p) for p in parts] == [3, 3, 2]
    np.testing.assert_array_equal(np.vstack(parts), RING)


def test_open_parts_of_a_ring_seen_twice_leave_the_second_round_out():
    ring2 = np.vstack([RING, RING])  # a walk that goes round twice: the second round senses nothing new
    sensed = [np.array([r * 4 + c]) for r, c in ring2]
    counts = np.bincount(np.concatenate(sensed), minlength=8)
    first, cells = open_parts(ring2, 2, sensed, counts)
    assert cells.tolist() == [4, 4]  # 3 moves each, where the equal cut's longest part has 7
    got = np.concatenate(open_part_cells(ring2, first, cells))
    assert sorted(map(tuple, got.tolist())) == sorted(map(tuple, RING.tolist()))
    assert open_parts(ring2, 2, sensed, counts, deadline=0.0) is None  # no time: the equal cut stays


def test_open_parts_need_a_stretch_sensed_elsewhere():
    sensed = [np.array([r * 4 + c]) for r, c in RING]  # every cell sensed once: nothing can be left out
    assert open_parts(RING, 2, sensed, np.ones(8, dtype=np.int64)) is None
    assert open_parts(RING, 9, sensed, np.ones(8, dtype=np.int64)) is None  # more robots than cells


def test_robots_left_over_by_one_cell_parts_stand_on_cells_left_out():
    ring2 = np.vstack([RING, RING])
    sensed = [np.arange(8)] + [np.array([], dtype=np.int64)] * 15  # the first cell sees the whole ring
    counts = np.bincount(np.concatenate(sensed), minlength=8)
    first, cells = open_parts(ring2, 3, sensed, counts)
    assert cells.tolist() == [1, 1, 1] and 0 in first.tolist() and len(set(first.tolist())) == 3


def test_weighted_cuts_balance_cost_not_cells():
    w = np.ones((2, 4))
    w[0, :] = 5.0  # the top row is five times as costly
    g = GridMap(np.zeros((2, 4), bool), weights=w)
    costs = step_costs(g, RING)
    assert costs.tolist() == [5, 5, 5, 3, 1, 1, 1, 3]
    cuts = equal_cuts(g, RING, 2)
    # total 24: the first part ends where the cumulative cost reaches 12
    assert cuts.tolist() == [0, 3]


def test_allocate_shares_in_proportion_with_at_least_one_each():
    assert allocate(5, [30, 10, 10], [100, 100, 100]) == [3, 1, 1]
    assert allocate(3, [32, 16], [32, 16]) == [2, 1]
    assert allocate(2, [1000, 1], [100, 100]) == [1, 1]
    assert allocate(10, [10, 10], [2, 100]) == [2, 8]  # caps push the excess elsewhere


def test_build_paths_travel_from_starts_by_shortest_path():
    g = GridMap(np.zeros((3, 4), bool))
    parts = parts_of(RING, equal_cuts(G24, RING, 2))  # starts (0, 0) and (1, 3)
    paths = build_paths(g, parts, [(2, 3), (2, 0)])
    # the robot at (2, 3) is next to (1, 3): it takes the part starting there, the other one (0, 0)
    assert paths[0][0].tolist() == [2, 3] and paths[0][1].tolist() == [1, 3]
    assert paths[1][:3].tolist() == [[2, 0], [1, 0], [0, 0]]
    assert len(paths[0]) == 1 + 4 and len(paths[1]) == 2 + 4
    assert assign_parts(g, [(2, 3), (2, 0)], [(0, 0), (1, 3)]) == [1, 0]


def test_build_paths_without_starts_are_the_parts():
    parts = parts_of(RING, equal_cuts(G24, RING, 2))
    paths = build_paths(G24, parts, None)
    for a, b in zip(paths, parts):
        np.testing.assert_array_equal(a, b)


# -- properties ------------------------------------------------------------------------------------
@given(st.integers(1, 80), st.integers(1, 90))
def test_unweighted_cuts_are_distinct_and_within_one_cell(k, n):
    cyc = np.zeros((k, 2), dtype=np.int64)
    cuts = equal_cuts(G24, cyc, n)
    assert len(cuts) == min(n, k)
    assert cuts[0] == 0 and (np.diff(cuts) > 0).all() and cuts[-1] < k
    lengths = np.diff(np.append(cuts, k))
    assert lengths.max() - lengths.min() <= 1


@given(st.lists(st.floats(1.0, 10.0), min_size=4, max_size=40), st.integers(1, 6))
def test_weighted_cuts_are_near_equal(weights, n):
    k = len(weights)
    g = GridMap(np.zeros((1, k), bool), weights=np.array([weights]))
    cyc = np.array([[0, c] for c in range(k)])  # not a walk, but step_costs only reads the cells
    cuts = equal_cuts(g, cyc, n)
    assert len(cuts) == min(n, k) and cuts[0] == 0 and (np.diff(cuts) > 0).all()
    cost = step_costs(g, cyc)
    part_cost = [cost[a:b].sum() for a, b in zip(cuts, np.append(cuts[1:], k))]
    assert max(part_cost) <= cost.sum() / len(cuts) + 2 * cost.max() + 1e-9


@given(st.integers(1, 40), st.lists(st.integers(1, 50), min_size=1, max_size=8))
def test_allocate_invariants(extra, sizes):
    n = len(sizes) + extra
    caps = [s for s in sizes]
    out = allocate(n, sizes, caps)
    assert len(out) == len(sizes)
    assert all(1 <= o for o in out)
    assert all(o <= c for o, c in zip(out, caps)) or sum(caps) < len(sizes)
    assert sum(out) == min(n, sum(caps))


@given(st.lists(st.integers(0, 5), min_size=4, max_size=40), st.integers(1, 6))
def test_open_parts_sense_what_the_walk_senses_and_beat_the_equal_cut(labels, n):
    # a walk of len(labels) positions; position k senses its label and the next one (cells 0..6)
    walk = np.column_stack([np.zeros(len(labels), int), np.arange(len(labels))])
    sensed = [np.array(sorted({x, x + 1})) for x in labels]
    counts = np.bincount(np.concatenate(sensed), minlength=7)
    got = open_parts(walk, n, sensed, counts)
    if got is None:  # no open cut beats the equal one (or the walk has fewer cells than robots)
        return
    first, cells = got
    assert len(first) == n and (cells >= 1).all()  # one part per robot
    assert cells.max() - 1 < -(-len(walk) // min(n, len(walk))) - 1  # shorter than the equal cut's longest
    kept = np.concatenate([(f + np.arange(c)) % len(walk) for f, c in zip(first, cells)])
    assert len(set(kept.tolist())) == len(kept)  # the parts do not overlap
    assert set(np.concatenate([sensed[k] for k in kept]).tolist()) == set(np.concatenate(sensed).tolist())
