"""Shared fixtures: pose tracks from the simulator's ground truth (no datasets needed)."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.analysis.track import PoseTrack
from bodypad.core import quat
from bodypad.core.skeleton import SEGMENTS, Skeleton
from bodypad.transports import open_source


@pytest.fixture(scope="session")
def fps_sim():
    return open_source("sim://fps-demo?speed=max").simulation


@pytest.fixture(scope="session")
def fps_track(fps_sim) -> PoseTrack:
    """8 s of the fps-demo scenario's true body at 100 Hz."""
    return PoseTrack.from_truth(fps_sim.truth(np.arange(0.0, 8.0, 0.01)))


@pytest.fixture(scope="session")
def random_track() -> PoseTrack:
    """Wild, smoothly varying segment orientations (every angle range, gimbal-lock poses included)."""
    rng = np.random.default_rng(7)
    n = 300
    t = np.arange(n) / 60.0
    rotvec = np.cumsum(rng.normal(0.0, 0.15, (n, len(SEGMENTS), 3)), axis=0)
    q = quat.from_rotvec(rotvec)
    pelvis = np.cumsum(rng.normal(0.0, 0.01, (n, 3)), axis=0) + [0.0, 0.0, 0.95]
    skeleton = Skeleton.from_height(1.8)
    return PoseTrack(t, skeleton.forward_kinematics(pelvis, q), q)
