"""Shared test fixtures: pinned Hypothesis settings and paths to the shared benchmark data."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

settings.register_profile(
    "ci", derandomize=True, deadline=None, max_examples=40,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
MAPS = SHARED / "benchmarks" / "maps"
MCPP = SHARED / "benchmarks" / "mcpp"
INSTANCES = ROOT / "instances"


@pytest.fixture
def maps_dir() -> Path:
    if not MAPS.exists():
        pytest.skip("../shared/benchmarks/maps is not beside the project")
    return MAPS


@pytest.fixture
def mcpp_dir() -> Path:
    if not MCPP.exists():
        pytest.skip("../shared/benchmarks/mcpp is not beside the project")
    return MCPP
