"""Where the package is put together: every registry filled in one place, once, at first use.

A new method or format is one line here (and its module); no module registers itself when imported.
Each entry names its implementation as ``"module:function"``, imported when it is first looked up, so
that reading the registries (the CLI's help, loading a map) does not import every planner.
"""

from __future__ import annotations

from .registry import COVER_METHODS, INSTANCE_LOADERS, SWEEP_METHODS

__all__ = ["assemble"]

_done = False


def assemble() -> None:
    """Fill :data:`COVER_METHODS`, :data:`SWEEP_METHODS` and :data:`INSTANCE_LOADERS` (once)."""
    global _done
    if _done:
        return
    _done = True
    COVER_METHODS.add_lazy("heuristic", "sweepopt.coverage.stc:heuristic_cover",
                          "the paper's pipeline: one spanning-tree tour cut into near-equal parts")
    COVER_METHODS.add_lazy("split-milp", "sweepopt.coverage.split_milp:split_milp_cover",
                          "the heuristic's tour, cut points and robot-to-part assignment by a MILP (min makespan); "
                          "the heuristic's plan if the checker finds it shorter")
    COVER_METHODS.add_lazy("forest", "sweepopt.coverage.tree_plans:forest_method",
                          "local search over N rooted trees, one closed tour per robot")
    COVER_METHODS.add_lazy("milp", "sweepopt.coverage.treecover:milp_cover",
                          "min-max tree cover MILP on the routes' fine-grid costs (warm start from forest), with LP "
                          "and trivial bounds; the heuristic's plan if the checker finds it shorter")
    COVER_METHODS.add_lazy("best", "sweepopt.coverage.best:best_cover",
                          "runs heuristic, split-milp and milp and keeps the best checked plan")
    SWEEP_METHODS.add_lazy("milp", "sweepopt.sweep.methods:milp_method",
                          "the solver layer: zone graph, robot-to-zone MILP, timing LP, a line kept by construction")
    SWEEP_METHODS.add_lazy("heuristic", "sweepopt.sweep.methods:heuristic_method",
                          "the paper's sweep: a line of robots, cooperative A*, repaired until secure")
    SWEEP_METHODS.add_lazy("best", "sweepopt.sweep.methods:best_method",
                          "runs milp and heuristic, judges both with the checker, keeps the best secure plan")
    INSTANCE_LOADERS.add_lazy(".toml", "sweepopt.instance:load_toml", "sweepopt instance file (map, team, sensor, options)")
    INSTANCE_LOADERS.add_lazy(".istc.json", "sweepopt.io.mcpp:load_istc", "MIP-MCPP coarse-graph instance (published benchmark)")
    INSTANCE_LOADERS.add_lazy(".mcpp", "sweepopt.io.mcpp:load_mcpp", "LS-MCPP fine-grid instance (published benchmark)")
