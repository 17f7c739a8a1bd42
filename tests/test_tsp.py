"""Closed-tour local search (coverage/tsp.py), used by the complete variant's re-tour."""

from __future__ import annotations

import time

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sweepopt.coverage.tsp import improve, local_search, tour_length


def _grid_points(rows: int, cols: int) -> np.ndarray:
    """Manhattan distances between the cells of a rows x cols block."""
    pts = np.array([(r, c) for r in range(rows) for c in range(cols)])
    return np.abs(pts[:, None, :] - pts[None, :, :]).sum(axis=2)


def test_a_4_by_4_block_in_a_scrambled_order_gets_a_shortest_tour_of_16():
    # 16 points at unit spacing: every closed tour has 16 edges of length >= 1, and 16 is reached
    D = _grid_points(4, 4)
    start = np.random.default_rng(1).permutation(16)
    t = improve(start, D, deadline=time.perf_counter() + 0.2)
    assert sorted(t.tolist()) == list(range(16))
    assert tour_length(t, D) == 16


def test_improve_works_on_a_subset_of_the_nodes_and_keeps_a_tour_nothing_beats():
    # nodes 2 = (0, 2), 5 = (1, 1), 7 = (1, 3), 11 = (2, 3) of the block: what comes back visits exactly
    # those and is no longer than the given order
    D = _grid_points(4, 4)
    given = np.array([2, 5, 11, 7])
    t = improve(given, D, deadline=time.perf_counter() + 0.1)
    assert sorted(t.tolist()) == [2, 5, 7, 11]
    assert tour_length(t, D) <= tour_length(given, D)
    square = np.array([0, 1, 5, 4])  # a unit square, already shortest: kept as given
    assert improve(square, D, deadline=time.perf_counter() + 0.1).tolist() == [0, 1, 5, 4]


@settings(max_examples=25, deadline=None, derandomize=True)
@given(n=st.integers(5, 40), seed=st.integers(0, 1000))
def test_local_search_keeps_every_node_once_and_never_lengthens_the_tour(n, seed):
    rng = np.random.default_rng(seed)
    pts = rng.integers(0, 30, size=(n, 2))
    D = np.abs(pts[:, None, :] - pts[None, :, :]).sum(axis=2)
    start = rng.permutation(n)
    t = local_search(start, D, deadline=float("inf"))
    assert sorted(t.tolist()) == list(range(n))
    assert tour_length(t, D) <= tour_length(start, D)
