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


class _Clock:
    """A stand-in for the ``time`` module whose clock moves only when a fake method says so."""

    def __init__(self) -> None:
        self.now = 0.0

    def perf_counter(self) -> float:
        return self.now


def _fake_methods(monkeypatch, uses: dict[str, float]):
    """Register methods that record the time limit they are given, use ``uses[name]`` of it (a
    fraction) on the fake clock, and return the heuristic's plan."""
    from sweepopt.coverage import best as best_mod
    from sweepopt.registry import COVER_METHODS

    clock, given = _Clock(), {}
    monkeypatch.setattr(best_mod, "time", clock)
    heuristic = COVER_METHODS["heuristic"]
    for name, part in uses.items():
        def method(instance, *, progress=None, _name=name, _part=part):
            given[_name] = instance.time_limit
            clock.now += _part * instance.time_limit
            return heuristic(instance)
        monkeypatch.setitem(COVER_METHODS._filled(), name, method)
    return clock, given


def test_best_shares_out_its_time_limit_and_passes_on_what_a_candidate_leaves(monkeypatch):
    clock, given = _fake_methods(monkeypatch, {"fake-a": 1.0, "fake-b": 0.25, "fake-c": 1.0})
    plan = sweepopt.cover(_instance(), "best", candidates=("fake-a", "fake-b", "fake-c"), time_limit=30.0)
    # equal weights: a third each of what is left; b uses a quarter of its 10 s, so c gets 20 - 2.5
    assert given == pytest.approx({"fake-a": 10.0, "fake-b": 10.0, "fake-c": 17.5})
    assert [c["budget"] for c in plan.meta["candidates"]] == pytest.approx([10.0, 10.0, 17.5])
    assert plan.meta["budget"] == {"time_limit": 30.0, "seconds": pytest.approx(clock.now)}
    assert clock.now == pytest.approx(30.0)


def test_best_gives_a_candidate_its_floor_when_an_earlier_one_overran(monkeypatch):
    from sweepopt.coverage.best import MIN_SHARE

    _, given = _fake_methods(monkeypatch, {"fake-a": 3.0, "fake-b": 1.0})
    sweepopt.cover(_instance(), "best", candidates=("fake-a", "fake-b"), time_limit=10.0)
    assert given == pytest.approx({"fake-a": 5.0, "fake-b": MIN_SHARE})


def test_best_gives_the_completion_what_the_method_left_of_its_share(monkeypatch):
    from sweepopt.coverage import best as best_mod

    _, given = _fake_methods(monkeypatch, {"fake-a": 0.5})
    seen = []

    def complete(plan, instance, *, time_limit=None):
        seen.append(time_limit)
        return plan
    monkeypatch.setattr(best_mod, "complete_plan", complete)
    sweepopt.cover(_instance(), "best", candidates=("fake-a",), variant="complete", time_limit=12.0)
    # weight 1 for the method and 1 for the completion: the method gets 6 s, uses 3, the completion has 9
    assert given == pytest.approx({"fake-a": 6.0})
    assert seen == pytest.approx([9.0])
