"""Maps for the bench tests, written to a temporary folder: small ones that plan in a blink and a
random one whose heuristic sweep takes far longer than any case limit the tests set."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_map(path: Path, blocked: np.ndarray) -> Path:
    """``blocked`` (True = obstacle) as a MovingAI ``.map`` file."""
    h, w = blocked.shape
    rows = ["".join("@" if b else "." for b in r) for r in blocked]
    path.write_text(f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows) + "\n")
    return path


def random_map(path: Path, n: int, *, density: float = 0.15, seed: int = 1) -> Path:
    return write_map(path, np.random.default_rng(seed).random((n, n)) < density)


def slow_map(folder: Path) -> Path:
    """56 x 56 random obstacles: ``sweep(method="heuristic")`` at R = 1 runs for about half a minute."""
    rng = np.random.default_rng(1)
    rng.random((40, 40))  # the same draw as random_map(n=40, seed=1) first, then the 56 x 56 one
    return write_map(folder / "slow-56.map", rng.random((56, 56)) < 0.15)


def open_map(path: Path, h: int, w: int) -> Path:
    return write_map(path, np.zeros((h, w), bool))
