"""Hand-built poses for the feature tests: the N-pose with chosen segments rotated, joints by FK."""

from __future__ import annotations

import numpy as np

from bodypad.core.pose import GaitState, LegGait, Pose
from bodypad.core.quat import from_axis_angle, multiply
from bodypad.core.skeleton import SEGMENT_INDEX, Skeleton

SKELETON = Skeleton.from_height(1.75)
X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


def rot(axis, deg: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of a right-hand rotation by `deg` degrees about `axis`."""
    return from_axis_angle(np.asarray(axis, float), np.radians(deg))


def make_pose(t_s: float = 0.0, rotations: dict[str, np.ndarray] | None = None, *, world: np.ndarray | None = None,
              fresh: dict[str, bool] | None = None, rate: dict[str, tuple[float, float, float]] | None = None,
              gait: GaitState | None = None) -> Pose:
    """N-pose with `rotations` (segment name -> quaternion, segment to world), then every segment
    turned by `world`; `fresh` overrides segment freshness (default all fresh)."""
    quats = np.tile([1.0, 0.0, 0.0, 0.0], (14, 1))
    for name, q in (rotations or {}).items():
        quats[SEGMENT_INDEX[name]] = q
    if world is not None:
        quats = multiply(np.broadcast_to(world, quats.shape), quats)
    joints = SKELETON.forward_kinematics(np.array([0.0, 0.0, 0.93]), quats)
    mask = np.ones(14, dtype=bool)
    for name, value in (fresh or {}).items():
        mask[SEGMENT_INDEX[name]] = value
    omega = np.zeros((14, 3))
    for name, w in (rate or {}).items():
        omega[SEGMENT_INDEX[name]] = w
    return Pose(t_s, joints, quats, mask, omega, gait, calibrated=True)


def standing_gait(left: str = "stance", right: str = "stance", strikes_left=(), strikes_right=(),
                  walking: bool = False, cadence: float = 0.0) -> GaitState:
    return GaitState(LegGait(left, tuple(strikes_left)), LegGait(right, tuple(strikes_right)), "left", walking,
                     cadence)
