"""From named body angles (degrees of freedom) to a `Pose`, and the leg geometry that keeps feet down.

Actions describe the body with the DOFs below (radians, metres; every one 0 in the N-pose), so they
can be blended by weighting. Signs follow the body frame (x forward, y left, z up):

- ``pelvis_dx, pelvis_dy``: horizontal pelvis offset from its N-pose place over the feet, heading frame.
- ``pelvis_yaw`` (turned left +), ``pelvis_pitch`` (tilted forward +), ``pelvis_roll`` (top to the left +).
- ``trunk_pitch`` (lean forward +), ``trunk_roll`` (lean left +), ``trunk_yaw`` (twist left +), relative
  to the pelvis; the clavicles move with the trunk.
- ``head_pitch`` (look down +), ``head_roll`` (tilt left +), ``head_yaw`` (turn left +), relative to the trunk.
- ``{side}_arm_elev``: shoulder elevation of the upper arm from hanging (0) towards the direction set by
  ``{side}_arm_plane`` (0 = sideways out, pi/2 = forward, > pi/2 across the body); ``{side}_arm_twist``
  external rotation about the arm; ``{side}_elbow`` flexion (0 = straight).
- ``{side}_knee`` flexion; ``{side}_foot_x/_y/_z``: the ankle's target offset from its N-pose place
  (heading frame; z = raised off the floor); ``lift``: the whole body raised (a jump's flight).

The pelvis height and the direction of each hip-to-ankle line are not DOFs: `ground` derives them so
that, with the given knee flexions, the ankles reach their targets. When the two legs ask for
different pelvis heights the higher one wins (a smooth maximum): the other foot then hovers a
little above its target rather than sinking into the floor. Blending two grounded poses therefore stays grounded: a body
blending from standing into sitting lowers its pelvis through the intermediate knee angles.
The knee points along the pelvis' forward axis.

The world pose adds the root: a point on the floor (x, y) and a heading (yaw about +z).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core.quat import from_axis_angle as axis_angle
from bodypad.core.quat import from_matrix, from_rotvec, multiply, rotate
from bodypad.core.skeleton import SEGMENT_INDEX, SEGMENTS, Skeleton, cross
from bodypad.sim.motion import Pose

Array = NDArray[np.float64]

SIDES = ("left", "right")
#: +1 for the left side, -1 for the right (mirror sign of lateral quantities).
SIDE_SIGN = {"left": 1.0, "right": -1.0}

DOFS: tuple[str, ...] = (
    "pelvis_dx", "pelvis_dy", "pelvis_yaw", "pelvis_pitch", "pelvis_roll", "lift",
    "trunk_pitch", "trunk_roll", "trunk_yaw", "head_pitch", "head_roll", "head_yaw",
    *(f"{s}_{d}" for s in SIDES for d in ("arm_elev", "arm_plane", "arm_twist", "elbow")),
    *(f"{s}_{d}" for s in SIDES for d in ("knee", "foot_x", "foot_y", "foot_z")),
)

Dofs = Mapping[str, Array]


_X, _Y, _Z = np.eye(3)


def _rz(angle: Array) -> Array:
    return axis_angle(_Z, angle)


def _euler(first: tuple[Array, Array], second: tuple[Array, Array], third: tuple[Array, Array]) -> Array:
    """Intrinsic rotation sequence: (axis, angle) pairs applied first, second, third."""
    return multiply(multiply(axis_angle(*first), axis_angle(*second)), axis_angle(*third))


def _unit(v: Array) -> Array:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def leg_extent_m(skeleton: Skeleton, knee_rad: ArrayLike) -> Array:
    """Hip-to-ankle distance for a knee flexion (law of cosines), metres."""
    a, b = skeleton.lengths_m["thigh_m"], skeleton.lengths_m["shin_m"]
    return np.sqrt(a * a + b * b + 2.0 * a * b * np.cos(np.asarray(knee_rad, dtype=np.float64)))


def knee_for_extent(skeleton: Skeleton, extent_m: ArrayLike) -> Array:
    """Knee flexion giving a hip-to-ankle distance (inverse of `leg_extent_m`; clamps at straight)."""
    a, b = skeleton.lengths_m["thigh_m"], skeleton.lengths_m["shin_m"]
    d = np.asarray(extent_m, dtype=np.float64)
    return np.arccos(np.clip((d * d - a * a - b * b) / (2.0 * a * b), -1.0, 1.0))


#: Rounding of `smooth_max`, metres: exact for equal or far-apart inputs, at most 0.28 x this below the
#: maximum in between.
SMOOTH_MAX_M = 0.002


def smooth_max(a: Array, b: Array, eps: float = SMOOTH_MAX_M) -> Array:
    """A C-infinity maximum, ``(a+b)/2 + d tanh(d/eps)`` with ``d = |a-b|/2`` smoothed."""
    d = 0.5 * (a - b)
    return 0.5 * (a + b) + d * np.tanh(d / eps)


def _pelvis_rotation(dofs: Dofs, n: int) -> Array:
    """(N, 4) pelvis orientation relative to the heading frame."""
    zero = np.zeros(n)
    yaw, pitch, roll = (np.broadcast_to(dofs.get(name, zero), (n,)) for name in ("pelvis_yaw", "pelvis_pitch",
                                                                                 "pelvis_roll"))
    return _euler((_Z, yaw), (_Y, pitch), (_X, -roll))


def standing_feet_m(skeleton: Skeleton) -> dict[str, Array]:
    """Ankle positions of the N-pose in the heading frame relative to the root point on the floor, metres."""
    half = skeleton.lengths_m["hip_spacing_m"] / 2
    ankle = skeleton.lengths_m["ankle_height_m"]
    return {"left": np.array([0.0, half, ankle]), "right": np.array([0.0, -half, ankle])}


def hip_offsets_m(skeleton: Skeleton, dofs: Dofs, n: int) -> dict[str, Array]:
    """(N, 3) hip joint offsets from the pelvis in the heading frame, per side."""
    rot = _pelvis_rotation(dofs, n)
    half = skeleton.lengths_m["hip_spacing_m"] / 2
    return {s: rotate(rot, np.array([0.0, SIDE_SIGN[s] * half, 0.0])) for s in SIDES}


def _feet(skeleton: Skeleton, dofs: Dofs, n: int) -> dict[str, Array]:
    """(N, 3) ankle targets in the heading frame relative to the root point, per side (before `lift`)."""
    zero = np.zeros(n)
    home = standing_feet_m(skeleton)
    return {s: home[s] + np.column_stack([np.broadcast_to(dofs.get(f"{s}_foot_{c}", zero), (n,)) for c in "xyz"])
            for s in SIDES}


def _pelvis_xy(dofs: Dofs, n: int) -> Array:
    zero = np.zeros(n)
    return np.column_stack([np.broadcast_to(dofs.get("pelvis_dx", zero), (n,)),
                            np.broadcast_to(dofs.get("pelvis_dy", zero), (n,))])


def ground(skeleton: Skeleton, dofs: Dofs, n: int) -> tuple[Array, dict[str, Array]]:
    """Pelvis position (N, 3, heading frame, relative to the root point) and hip-to-ankle vectors per side.

    Each leg, flexed at its knee, asks for the pelvis height that puts its ankle on its target; the
    pelvis takes the larger (`smooth_max`), raised by ``lift``.
    """
    zero = np.zeros(n)
    feet = _feet(skeleton, dofs, n)
    hips = hip_offsets_m(skeleton, dofs, n)
    xy = _pelvis_xy(dofs, n)
    heights = []
    for side in SIDES:
        extent = leg_extent_m(skeleton, np.broadcast_to(dofs.get(f"{side}_knee", zero), (n,)))
        horizontal = feet[side][:, :2] - xy - hips[side][:, :2]
        vertical = np.sqrt(np.maximum(extent ** 2 - np.sum(horizontal ** 2, axis=1), 0.0))
        heights.append(feet[side][:, 2] + vertical - hips[side][:, 2])
    lift = np.broadcast_to(dofs.get("lift", zero), (n,))
    pelvis = np.column_stack([xy, smooth_max(heights[0], heights[1]) + lift])
    raised = np.column_stack([zero, zero, lift])
    return pelvis, {s: feet[s] + raised - pelvis - hips[s] for s in SIDES}


#: Rounding of `knees_for_pelvis`' reach limit, metres.
SOFT_REACH_M = 0.004


def soft_min(x: Array, limit: float, width: float) -> Array:
    """``limit - width * log(1 + exp((limit - x) / width))``: x well below the limit, the limit well above it."""
    return limit - width * np.logaddexp(0.0, (limit - x) / width)


def knees_for_pelvis(skeleton: Skeleton, dofs: Dofs, n: int, pelvis_z_m: Array,
                     min_knee_rad: float = np.radians(8.0)) -> dict[str, Array]:
    """Knee flexions that put the ankles on their targets with the pelvis at height `pelvis_z_m` (N,).

    For actions that script the pelvis height (walking, jumping). The hip-to-ankle distance is
    limited smoothly (`soft_min`, `SOFT_REACH_M`) to that of a knee flexed by `min_knee_rad`, so the
    knee angle stays a smooth function of time (the inverse kinematics of a nearly straight leg is
    singular); a target beyond that reach is missed by the shortfall (the foot hovers).
    """
    feet = _feet(skeleton, dofs, n)
    hips = hip_offsets_m(skeleton, dofs, n)
    pelvis = np.column_stack([_pelvis_xy(dofs, n), pelvis_z_m])
    reach = float(leg_extent_m(skeleton, min_knee_rad))
    return {s: knee_for_extent(skeleton, soft_min(np.linalg.norm(feet[s] - pelvis - hips[s], axis=1), reach,
                                                  SOFT_REACH_M))
            for s in SIDES}


def build_pose(skeleton: Skeleton, dofs: Dofs, root_xy_m: Array, heading_rad: Array) -> Pose:
    """The world pose for DOFs at N times, with the root point (N, 2) on the floor and heading (N,)."""
    n = len(heading_rad)
    zero = np.zeros(n)

    def dof(name: str) -> Array:
        return np.broadcast_to(np.asarray(dofs.get(name, zero), dtype=np.float64), (n,))

    heading = _rz(heading_rad)
    pelvis_rot = multiply(heading, _pelvis_rotation(dofs, n))
    chest_rot = multiply(pelvis_rot, _euler((_Y, dof("trunk_pitch")), (_X, -dof("trunk_roll")), (_Z, dof("trunk_yaw"))))
    head_rot = multiply(chest_rot, _euler((_Y, dof("head_pitch")), (_X, -dof("head_roll")), (_Z, dof("head_yaw"))))
    quat = np.empty((n, len(SEGMENTS), 4))
    quat[:, SEGMENT_INDEX["chest"]] = chest_rot
    quat[:, SEGMENT_INDEX["head"]] = head_rot
    for side in SIDES:
        s = SIDE_SIGN[side]
        elev, plane = dof(f"{side}_arm_elev"), dof(f"{side}_arm_plane")
        swing = from_rotvec(elev[:, None] * np.column_stack([s * np.cos(plane), -np.sin(plane), zero]))
        upper = multiply(chest_rot, multiply(swing, axis_angle(_Z, s * dof(f"{side}_arm_twist"))))
        quat[:, SEGMENT_INDEX[f"{side}_clavicle"]] = chest_rot
        quat[:, SEGMENT_INDEX[f"{side}_upper_arm"]] = upper
        quat[:, SEGMENT_INDEX[f"{side}_forearm"]] = multiply(upper, axis_angle(_Y, -dof(f"{side}_elbow")))
        quat[:, SEGMENT_INDEX[f"{side}_pelvis"]] = pelvis_rot

    pelvis_local, legs = ground(skeleton, dofs, n)
    pelvis_m = np.column_stack([root_xy_m, zero]) + rotate(heading, pelvis_local)
    a, b = skeleton.lengths_m["thigh_m"], skeleton.lengths_m["shin_m"]
    forward = rotate(pelvis_rot, _X)
    for side in SIDES:
        u = rotate(heading, _unit(legs[side]))
        extent = leg_extent_m(skeleton, dof(f"{side}_knee"))
        cos_hip = np.clip((a * a + extent * extent - b * b) / (2.0 * a * extent), -1.0, 1.0)
        sin_hip = np.sqrt(1.0 - cos_hip * cos_hip)
        normal = _unit(cross(-u, forward))
        back = cross(normal, u)
        thigh_dir = cos_hip[:, None] * u - sin_hip[:, None] * back
        shin_dir = (extent[:, None] * u - a * thigh_dir) / b
        for segment, direction in ((f"{side}_thigh", thigh_dir), (f"{side}_shin", shin_dir)):
            z_axis = -_unit(direction)
            x_axis = cross(normal, z_axis)
            matrix = np.stack([x_axis, normal, z_axis], axis=-1)
            quat[:, SEGMENT_INDEX[segment]] = from_matrix(matrix)
    return Pose(pelvis_m=pelvis_m, segment_quat=quat)
