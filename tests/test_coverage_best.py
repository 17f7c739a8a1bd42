"""Method "best": the checked best of several methods."""

from __future__ import annotations

import numpy as np
import pytest

import sweepopt
from sweepopt import GridMap, Instance, Sensor, UnknownOptionError


def _instance() -> Instance:
    obs = np.zeros((8, 12), bool)
    obs[3:5, 5:7] = True
    return Instance(grid=GridMap(obs), sensor=Sensor(0), robots=3, starts=((0, 0), (0, 1), (7, 11)),
                    variant="improved", time_limit=10.0)


def test_best_is_no_worse_than_any_candidate_and_says_which_won():
    inst = _instance()
    plan = sweepopt.cover(inst, "best")
    cands = plan.meta["candidates"]
    assert [c["method"] for c in cands] == ["heuristic", "split-milp", "milp"]
    assert plan.report["valid"]
    assert plan.method == f"best:{plan.meta['chosen']}"
    full = [c for c in cands if c.get("valid") and c["coverage"] == plan.report["coverage"]]
    assert plan.report["makespan"] == min(c["makespan"] for c in full)
    for c in cands[:2]:  # each candidate's figure is what the checker says of that method's own plan
        # (milp's warm start is a time-capped local search, not reproducible to the step: left out)
        alone = sweepopt.cover(inst, c["method"])
        assert alone.report["makespan"] == c["makespan"]


def test_best_rejects_an_unknown_candidate():
    with pytest.raises(UnknownOptionError, match="unknown coverage method 'nope'"):
        sweepopt.cover(_instance(), "best", candidates=("heuristic", "nope"))
