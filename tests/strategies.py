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
