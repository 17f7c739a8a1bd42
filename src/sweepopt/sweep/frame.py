"""The sweep frame, as the sweep pipeline sees it: a re-export of :mod:`sweepopt.frame`.

The four directions, the line axis and the transforms are defined once, in :mod:`sweepopt.frame`, which
the checker uses too; this module keeps the names that :mod:`sweepopt.sweep` imports from ``.frame``.
"""

from __future__ import annotations

from ..frame import DIRECTIONS, Frame, check_direction

__all__ = ["Frame", "DIRECTIONS", "check_direction"]
