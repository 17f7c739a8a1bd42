"""The generic solver layer: the model builder, the HiGHS and cvxpy adapters, status handling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sweepopt.errors import InstanceError, SolverError, UnknownOptionError
from sweepopt.solve import BACKENDS, STATUS_MAP, LinearModel, SolveResult, solve, write_model
from sweepopt.solve.result import STATUSES


def knapsack() -> tuple[LinearModel, np.ndarray]:
    m = LinearModel("knapsack")
    x = m.add_vars("take", ["a", "b", "c", "d"], ub=1, integer=True, cost=[-10, -13, -7, -8])
    m.add_row((x, [4, 6, 3, 5]), ub=10, name="capacity")
    return m, x  # optimum: a + b (weight 10, value 23)


def hard_model(n: int = 120, k: int = 6, seed: int = 3) -> LinearModel:
    """A multi-dimensional 0-1 knapsack that no solver closes in 10 ms."""
    rng = np.random.default_rng(seed)
    m = LinearModel("mdk")
    m.add_vars("x", n, ub=1, integer=True, cost=-rng.integers(50, 100, n))
    W = rng.integers(20, 60, (k, n))
    m.add_rows(W, ub=W.sum(axis=1) // 2, prefix="cap")
    return m


def test_knapsack_optimal_with_bound_equal_to_objective():
    m, x = knapsack()
    r = solve(m)
    assert r.status == "optimal" and r.proven_optimal
    assert r.objective == pytest.approx(-23)
    assert r.bound == pytest.approx(r.objective)
    assert r.gap == pytest.approx(0)
    assert r.backend == "highs" and r.limit is None
    assert np.round(r.values[x]).tolist() == [1, 1, 0, 0]


def test_relaxation_is_an_lp_with_a_lower_objective():
    m, _ = knapsack()
    lp = m.relax()
    assert not lp.is_mip and m.is_mip
    r = solve(lp)
    assert r.status == "optimal"
    assert r.objective <= -23 - 1e-9  # the LP is a relaxation
    assert r.nodes is None


def test_infeasible_is_a_status():
    m = LinearModel("infeasible")
    x = m.add_vars("x", 2, ub=1, integer=True)
    m.add_row((x, [1, 1]), lb=3, name="too_much")
    r = solve(m)
    assert r.status == "infeasible" and not r.has_solution and r.values is None


def test_infeasible_lp_is_a_status():
    m = LinearModel("infeasible_lp")
    x = m.add_vars("x", 2, ub=1)
    m.add_row((x, [1, 1]), lb=3)
    assert solve(m).status == "infeasible"


def test_unbounded_is_a_status():
    m = LinearModel("unbounded")
    m.add_var("x", cost=-1.0)
    assert solve(m).status == "unbounded"


def test_time_limit_never_claims_optimal():
    r = solve(hard_model(), time_limit=0.01)
    assert r.status in ("feasible", "no-solution")
    assert r.limit == "time"
    if r.status == "feasible":
        assert r.objective is not None and r.values is not None
    else:
        assert r.objective is None and r.values is None


def test_a_mip_stops_when_asked():
    asked = []
    res = solve(hard_model(), time_limit=30, stop=lambda: asked.append(1) or True)
    assert asked and res.limit == "interrupt" and res.status != "optimal"
    assert "stopped when asked" in res.message


def test_a_stop_that_never_says_yes_changes_nothing():
    m, _ = knapsack()
    res = solve(m, stop=lambda: False)
    assert res.status == "optimal" and res.objective == -23 and "stopped" not in res.message


def test_only_highs_can_be_stopped():
    cp = pytest.importorskip("cvxpy")
    x = cp.Variable(boolean=True)
    with pytest.raises(InstanceError, match="stop: only the highs backend"):
        solve(cp.Problem(cp.Minimize(x)), backend="cvxpy", stop=lambda: True)


def test_warm_start_is_accepted_and_reported():
    m, x = knapsack()
    start = np.zeros(m.num_cols)
    start[x[[0, 1]]] = 1
    r = solve(m, initial=start)
    assert r.status == "optimal" and "warm start feasible" in r.message
    partial = np.full(m.num_cols, np.nan)
    partial[x[0]] = 1
    r = solve(m, initial=partial)
    assert r.status == "optimal" and "partial" in r.message


@pytest.mark.parametrize("suffix", [".lp", ".mps"])
def test_model_files_are_written_and_read_back(tmp_path, suffix):
    import highspy

    m, _ = knapsack()
    path = write_model(m, tmp_path / f"knap{suffix}")
    text = path.read_text()
    assert "take_a" in text and "capacity" in text  # names survive
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.readModel(str(path))
    h.run()
    assert h.getNumCol() == 4 and h.getNumRow() == 1
    assert h.getInfo().objective_function_value == pytest.approx(-23)


def test_write_model_rejects_other_suffixes(tmp_path):
    m, _ = knapsack()
    with pytest.raises(InstanceError, match="path"):
        write_model(m, tmp_path / "model.txt")


def test_batch_rows_names_and_duplicates():
    m = LinearModel("batch")
    x = m.add_vars("x", [(0, 0), (0, 1), (1, 0)], cost=1)
    m.add_row({int(x[0]): 1.0, int(x[1]): 2.0}, lb=1)
    m.add_row((np.array([x[2], x[2]]), [1.0, 1.0]), lb=4)  # repeated columns add up
    rows = m.add_rows_coo([0, 1], [x[0], x[1]], [1.0, 1.0], lb=[0.5, 0.0], ub=[np.inf, 3.0], prefix="extra")
    assert rows.tolist() == [2, 3]
    a = m.to_arrays()
    assert a.A.shape == (4, 3)
    assert a.A[1, 2] == 2.0
    assert m.col_names == ["x_0_0", "x_0_1", "x_1_0"]
    assert m.row_names[2:] == ["extra_0", "extra_1"]
    r = solve(m)
    assert r.status == "optimal" and r.objective == pytest.approx(0.5 + 0.25 + 2.0)
    assert m.violation(r.values) < 1e-7


def test_large_batch_builds():
    m = LinearModel("large")
    x = m.add_vars("x", 100_000, ub=1, cost=1)
    rows = np.arange(100_000) // 10
    m.add_rows_coo(rows, x, np.ones(100_000), lb=np.ones(10_000), ub=np.inf, prefix="sum")
    assert m.to_arrays().A.nnz == 100_000
    r = solve(m)
    assert r.status == "optimal" and r.objective == pytest.approx(10_000)


def test_objective_offset_and_maximize():
    m = LinearModel("max", sense="maximize")
    x = m.add_var("x", ub=2, integer=True, cost=3)
    m.offset = 1.0
    r = solve(m)
    assert r.status == "optimal" and r.objective == pytest.approx(7) and r.values[x] == pytest.approx(2)


def test_empty_model_is_optimal_at_its_offset():
    m = LinearModel("empty")
    m.offset = 4.0
    r = solve(m)
    assert r.status == "optimal" and r.objective == 4.0


def test_status_map_covers_every_highs_status():
    import highspy

    names = set(highspy.HighsModelStatus.__members__)
    assert names <= set(STATUS_MAP)
    assert {s for s, _ in STATUS_MAP.values()} <= set(STATUSES)


@pytest.mark.parametrize(
    "kwargs, word",
    [({"time_limit": 0}, "time_limit"), ({"time_limit": -1.0}, "time_limit"), ({"time_limit": "60"}, "time_limit"),
     ({"gap": 1.5}, "gap"), ({"gap": -0.1}, "gap"), ({"threads": 0}, "threads"), ({"seed": 1.5}, "seed")],
)
def test_bad_arguments_name_the_argument(kwargs, word):
    m, _ = knapsack()
    with pytest.raises(InstanceError, match=word):
        solve(m, **kwargs)


def test_bad_initial_shape():
    m, _ = knapsack()
    with pytest.raises(InstanceError, match="initial"):
        solve(m, initial=np.zeros(3))


def test_unknown_backend_lists_the_valid_ones():
    m, _ = knapsack()
    with pytest.raises(UnknownOptionError, match="cvxpy, highs"):
        solve(m, backend="gurobi")
    assert list(BACKENDS) == ["cvxpy", "highs"]


def test_highs_backend_wants_a_linear_model():
    with pytest.raises(InstanceError, match="LinearModel"):
        solve("not a model")


def test_cvxpy_backend_milp_with_bound():
    import cvxpy as cp

    x = cp.Variable(4, boolean=True)
    prob = cp.Problem(cp.Minimize(-np.array([10, 13, 7, 8]) @ x + 5), [np.array([4, 6, 3, 5]) @ x <= 10])
    r = solve(prob, backend="cvxpy", time_limit=10, gap=0)
    assert r.status == "optimal" and r.backend == "cvxpy"
    assert r.objective == pytest.approx(-18)
    assert r.bound == pytest.approx(-18)
    assert r.gap == pytest.approx(0, abs=1e-9)


def test_cvxpy_backend_infeasible():
    import cvxpy as cp

    x = cp.Variable(2, integer=True)
    prob = cp.Problem(cp.Minimize(cp.sum(x)), [x >= 0, x <= 1, cp.sum(x) >= 3])
    r = solve(prob, backend="cvxpy")
    assert r.status == "infeasible" and r.objective is None


def test_cvxpy_backend_rejects_other_objects():
    with pytest.raises(SolverError, match="cvxpy.Problem"):
        solve(LinearModel(), backend="cvxpy")


def test_result_to_dict_drops_values():
    m, _ = knapsack()
    d = solve(m).to_dict()
    assert "values" not in d and d["status"] == "optimal" and math.isclose(d["objective"], -23)
    assert SolveResult(**d).status == "optimal"


def market_split() -> LinearModel:
    """Equality knapsacks (Cornuejols-Dawande): no incumbent comes quickly without heuristics."""
    rng = np.random.default_rng(1)
    A = rng.integers(0, 100, (3, 30))
    m = LinearModel("market_split")
    m.add_vars("x", 30, ub=1, integer=True)
    b = A.sum(axis=1) // 2
    m.add_rows(A, lb=b, ub=b, prefix="split")
    return m


def test_time_limit_without_incumbent_is_no_solution():
    r = solve(market_split(), time_limit=0.01, options={"mip_heuristic_effort": 0.0})
    assert r.status == "no-solution" and r.limit == "time"
    assert r.objective is None and r.values is None and not r.has_solution


def test_node_limit_is_labelled():
    r = solve(market_split(), options={"mip_max_nodes": 1, "mip_heuristic_effort": 0.0})
    assert r.status == "no-solution" and r.limit == "solutions"


def test_unbounded_mip_is_a_status():
    m = LinearModel("unbounded_mip")
    m.add_var("x", integer=True, cost=-1.0)
    assert solve(m).status == "unbounded"


def test_bad_raw_option_is_an_instance_error():
    m, _ = knapsack()
    with pytest.raises(InstanceError, match="no_such_option"):
        solve(m, options={"no_such_option": 1})


def test_threads_can_change_between_solves():
    m, _ = knapsack()
    for threads in (1, 2, None, 1):
        assert solve(m, threads=threads).status == "optimal"


def test_cvxpy_backend_time_limit_is_labelled():
    import cvxpy as cp

    rng = np.random.default_rng(3)
    n, k = 120, 6
    W = rng.integers(20, 60, (k, n))
    x = cp.Variable(n, boolean=True)
    prob = cp.Problem(cp.Minimize(-rng.integers(50, 100, n) @ x), [W @ x <= W.sum(axis=1) // 2])
    r = solve(prob, backend="cvxpy", time_limit=0.01, threads=1)
    assert r.status in ("feasible", "no-solution") and r.limit == "time"


def test_set_cost_set_bounds_and_copies_are_independent():
    m, x = knapsack()
    lp = m.relax()
    m.set_cost(x[0], -100)
    m.set_bounds(x[1], ub=0)
    r = solve(m)
    assert r.values[x[1]] == pytest.approx(0) and r.values[x[0]] == pytest.approx(1)
    assert lp.to_arrays().c[0] == -10 and lp.to_arrays().ub[1] == 1  # the copy kept the old model
    assert m.is_mip and not lp.is_mip


def test_builder_rejects_bad_input():
    m = LinearModel("bad")
    with pytest.raises(ValueError, match="lb > ub"):
        m.add_vars("x", 2, lb=1, ub=0)
    x = m.add_vars("x", 2)
    with pytest.raises(ValueError, match="column"):
        m.add_row(([0, 5], [1, 1]), ub=1)
    with pytest.raises(ValueError, match="expected a scalar or 2 values"):
        m.add_vars("y", 2, cost=[1, 2, 3])
    with pytest.raises(ValueError, match="sense"):
        LinearModel("s", sense="up")
    assert m.num_cols == 2 and m.num_rows == 0 and x.tolist() == [0, 1]


def test_no_highs_banner_when_sys_stdout_is_a_copy_of_fd_1(tmp_path):
    """A Jupyter kernel's ``sys.stdout.fileno()`` is a copy of the original descriptor while fd 1 goes to the
    cell: the banner HiGHS prints on the C stdout must be silenced on fd 1 itself."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    script = tmp_path / "kernel_like.py"
    script.write_text(
        "import io, os, sys\n"
        "sys.stdout = io.TextIOWrapper(os.fdopen(os.dup(1), 'wb'), write_through=True)\n"
        "from sweepopt.solve.highs import new_highs\n"
        "new_highs()\n"
        "print('done')\n")
    src = str(Path(__file__).resolve().parents[1] / "src")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60,
                         env={**os.environ, "PYTHONPATH": src})
    assert out.returncode == 0, out.stderr
    assert "done" in out.stdout and "HiGHS" not in out.stdout


_KEYS = st.one_of(st.integers(-3, 30), st.booleans(), st.text("ab-_ .1", max_size=4),
                  st.tuples(st.integers(-2, 12), st.integers(0, 12)), st.tuples(st.integers(0, 5)), st.just(()))


@given(prefix=st.sampled_from(["t", "x_1", "a.b", "_p", "p_", "3d", "flow[2]", "", "ab-c"]),
       keys=st.lists(_KEYS, max_size=8), counted=st.booleans())
def test_fast_names_are_the_names_clean_name_gives(prefix, keys, counted):
    """The regex-free naming path gives exactly what :func:`clean_name` does, for any prefix and key."""
    from sweepopt.solve.model import _index_name, _index_names

    keys = range(len(keys)) if counted else keys
    assert list(_index_names(prefix, keys)) == [_index_name(prefix, k) for k in keys]


def test_time_limit_counts_the_loading(monkeypatch):
    """HiGHS's clock starts at ``run``: what loading took is taken off the limit HiGHS is given."""
    import time as _time

    from sweepopt.solve import highs as backend

    made, load = [], backend._load

    def new_highs(threads=None):
        made.append(backend.highspy_module().Highs())
        made[-1].setOptionValue("output_flag", False)
        return made[-1]

    def slow_load(h, model):
        _time.sleep(0.4)
        load(h, model)

    monkeypatch.setattr(backend, "new_highs", new_highs)
    monkeypatch.setattr(backend, "_load", slow_load)
    r = solve(hard_model(), time_limit=1.0)
    given_to_highs = made[-1].getOptionValue("time_limit")
    given_to_highs = given_to_highs[1] if isinstance(given_to_highs, tuple) else given_to_highs
    assert given_to_highs <= 0.6 + 1e-6
    assert r.limit == "time" or r.status == "optimal"


def test_a_run_past_its_time_limit_says_by_how_much(monkeypatch):
    """HiGHS checks its limit between steps; when one step carries it past the limit the message says so."""
    import time as _time

    from sweepopt.solve import highs as backend

    run = backend._run_within

    def long_step(h, time_limit, t0):
        run(h, time_limit, t0)
        _time.sleep(1.0)  # as a long round of root cuts does

    monkeypatch.setattr(backend, "_run_within", long_step)
    r = solve(hard_model(), time_limit=0.3)
    note = [p for p in r.message.split("; ") if p.startswith(backend.OVERRUN_PREFIX)]
    assert len(note) == 1 and "past its 0.3 s time limit" in note[0]
    assert r.time >= 1.3


def test_a_run_within_its_time_limit_has_no_overrun_note():
    r = solve(hard_model(), time_limit=5.0)
    assert "past its" not in r.message
