"""Where the package is put together: every registry filled in one place, once, at import.

A new method or format is one line here (and its module); no module registers itself when imported.
"""

from __future__ import annotations

from .coverage.best import best_cover
from .coverage.split_milp import split_milp_cover
from .coverage.stc import heuristic_cover
from .coverage.tree_plans import forest_method
from .coverage.treecover import milp_cover
from .instance import load_toml
from .io.mcpp import load_istc, load_mcpp
from .registry import COVER_METHODS, INSTANCE_LOADERS, SWEEP_METHODS
from .sweep.methods import best_method, heuristic_method, milp_method

__all__ = ["assemble"]


def assemble() -> None:
    """Fill :data:`COVER_METHODS`, :data:`SWEEP_METHODS` and :data:`INSTANCE_LOADERS` (once)."""
    if len(COVER_METHODS):
        return
    COVER_METHODS.add("heuristic", heuristic_cover,
                      "the paper's pipeline: one spanning-tree tour cut into near-equal parts")
    COVER_METHODS.add("split-milp", split_milp_cover,
                      "the heuristic's tour, cut points and robot-to-part assignment by a MILP (min makespan); "
                      "the heuristic's plan if the checker finds it shorter")
    COVER_METHODS.add("forest", forest_method,
                      "local search over N rooted trees, one closed tour per robot")
    COVER_METHODS.add("milp", milp_cover,
                      "min-max tree cover MILP on the routes' fine-grid costs (warm start from forest), with LP "
                      "and trivial bounds; the heuristic's plan if the checker finds it shorter")
    COVER_METHODS.add("best", best_cover,
                      "runs heuristic, split-milp and milp and keeps the best checked plan")
    SWEEP_METHODS.add("milp", milp_method,
                      "the solver layer: zone graph, robot-to-zone MILP, timing LP, a line kept by construction")
    SWEEP_METHODS.add("heuristic", heuristic_method,
                      "the paper's sweep: a line of robots, cooperative A*, repaired until secure")
    SWEEP_METHODS.add("best", best_method,
                      "runs milp and heuristic, judges both with the checker, keeps the best secure plan")
    INSTANCE_LOADERS.add(".toml", load_toml, "sweepopt instance file (map, team, sensor, options)")
    INSTANCE_LOADERS.add(".istc.json", load_istc, "MIP-MCPP coarse-graph instance (published benchmark)")
    INSTANCE_LOADERS.add(".mcpp", load_mcpp, "LS-MCPP fine-grid instance (published benchmark)")
