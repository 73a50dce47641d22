"""Fixtures for the simulator tests: a CMU motion-capture clip from the datasets folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.support.sim import data_dir


@pytest.fixture
def cmu_walk() -> Path:
    path = data_dir() / "cmu_bvh" / "131_02.bvh"
    if not path.exists():
        pytest.skip(f"CMU BVH clip not found at {path} (set BODYPAD_DATA to the datasets folder)")
    return path
