"""Hypothesis strategies that build valid grids directly."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from scipy import ndimage

from sweepopt import GridMap


@st.composite
def grids(draw, min_side: int = 3, max_side: int = 14, max_density: float = 0.3, connected: bool = True) -> GridMap:
    """A random obstacle grid with at least one free cell; ``connected`` keeps the largest free component."""
    h = draw(st.integers(min_side, max_side))
    w = draw(st.integers(min_side, max_side))
    density = draw(st.floats(0.0, max_density))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    obs = rng.random((h, w)) < density
    if obs.all():
        obs[0, 0] = False
    if connected:
        lab, n = ndimage.label(~obs)
        if n > 1:
            sizes = ndimage.sum(np.ones_like(lab), lab, index=range(1, n + 1))
            keep = 1 + int(np.argmax(sizes))
            obs = lab != keep
    return GridMap(obs, name=f"random-{h}x{w}-{seed}")


@st.composite
def cover_instances(draw, max_side: int = 12, max_robots: int = 4, with_starts: bool | None = None):
    """A coverage instance on a connected random grid: 1..``max_robots`` robots, range 0 or 1, with start
    cells (distinct free cells) or without (``with_starts=None``: either)."""
    from sweepopt import Instance, Sensor

    grid = draw(grids(min_side=3, max_side=max_side, max_density=0.25))
    free = [tuple(map(int, c)) for c in np.argwhere(grid.free)]
    k = draw(st.integers(1, min(max_robots, len(free))))
    r = draw(st.integers(0, 1))
    starts = None
    if with_starts if with_starts is not None else draw(st.booleans()):
        picks = draw(st.lists(st.integers(0, len(free) - 1), min_size=k, max_size=k, unique=True))
        starts = tuple(free[i] for i in picks)
    return Instance(grid=grid, sensor=Sensor(r), robots=k, starts=starts, time_limit=2.0, name=grid.name)
