"""What a simulated body's motion is, and its derivatives.

A `Motion` (a scenario or a retargeted BVH clip) maps times to a `Pose`: the pelvis position and the
14 segment orientations of `bodypad.core.skeleton`. It also carries its ground-truth events (scripted
gestures, heel strikes). `kinematics` differentiates a motion at given times into what IMU synthesis
needs: orientations, angular velocity and acceleration of every segment, joint positions and
accelerations.

Motions are smooth (C2) noise-free functions of time, analytic or spline-interpolated, so their
derivatives are taken by central differences with a small step `DIFF_STEP_S`: the truncation error
is O(h^2) (about 1e-6 relative for body motion below 10 Hz), round-off about 1e-9 m/s^2 — far below
any sensor's noise. This is differentiating an exact trajectory, not noisy data.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from bodypad.core.quat import conjugate, multiply, to_rotvec
from bodypad.core.skeleton import Skeleton

Array = NDArray[np.float64]

#: Central-difference step for derivatives of a motion, seconds.
DIFF_STEP_S = 1e-3


@dataclass(frozen=True)
class Pose:
    """Body poses at N times: `pelvis_m` (N, 3) metres, world; `segment_quat` (N, 14, 4) scalar-first."""

    pelvis_m: Array
    segment_quat: Array


@dataclass(frozen=True)
class Event:
    """A ground-truth event in the motion, times in seconds of simulated time.

    `kind` is the action (``raise_hand``, ``swipe``, ``lean``, ``jump`` …) or ``heel_strike``;
    `t_start_s` when the movement begins, `t_active_s` when the pose is reached (or, for a swipe, the
    middle of the sweep, the arm straight ahead; for a jump, take-off; for a heel strike, contact),
    `t_end_s` when it is released. `side` is ``left``/``right`` where it applies.
    """

    kind: str
    t_start_s: float
    t_active_s: float
    t_end_s: float
    side: str | None = None
    detail: dict[str, object] = field(default_factory=dict)


class Motion(Protocol):
    """A body moving over time (`ScenarioMotion`, `BvhMotion`)."""

    skeleton: Skeleton
    #: Scripted length in seconds (may be inf); after it the motion holds or continues as documented.
    duration_s: float
    events: list[Event]
    #: Heel-strike (initial contact) times per foot, ``{"left": (K,), "right": (M,)}`` seconds.
    heel_strikes_s: dict[str, Array]

    def pose(self, t_s: Array) -> Pose:
        """Poses at times `t_s` (N,) seconds."""
        ...


@dataclass(frozen=True)
class Kinematics:
    """Segment and joint kinematics at N times, world frame.

    segment_quat (N, 14, 4) scalar-first segment->world; omega_rad_s and alpha_rad_s2 (N, 14, 3) the
    segments' angular velocity and acceleration in the world frame; joint_m and joint_acc_m_s2
    (N, 15, 3) joint positions and accelerations (no gravity).
    """

    segment_quat: Array
    omega_rad_s: Array
    alpha_rad_s2: Array
    joint_m: Array
    joint_acc_m_s2: Array


def wxyz_to_xyzw(q: Array) -> Array:
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def xyzw_to_wxyz(q: Array) -> Array:
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def kinematics(motion: Motion, t_s: Array, step_s: float = DIFF_STEP_S) -> Kinematics:
    """Differentiate `motion` at times `t_s` (N,) by central differences of step `step_s`.

    Angular velocity at t is the mean of ``log(R(t+h) R(t)^T)/h`` and ``log(R(t) R(t-h)^T)/h`` (world
    frame), angular acceleration their difference over h; joint acceleration
    ``(P(t+h) - 2P(t) + P(t-h)) / h^2``. All three are O(h^2) accurate.
    """
    t = np.asarray(t_s, dtype=np.float64)
    n = len(t)
    h = step_s
    pose = motion.pose(np.concatenate([t - h, t, t + h]))
    quat = pose.segment_quat.reshape(3, n, -1, 4)
    w_fwd = to_rotvec(multiply(quat[2], conjugate(quat[1]))) / h
    w_back = to_rotvec(multiply(quat[1], conjugate(quat[0]))) / h
    joints = motion.skeleton.forward_kinematics(pose.pelvis_m, pose.segment_quat).reshape(3, n, -1, 3)
    return Kinematics(
        segment_quat=quat[1],
        omega_rad_s=0.5 * (w_fwd + w_back),
        alpha_rad_s2=(w_fwd - w_back) / h,
        joint_m=joints[1],
        joint_acc_m_s2=(joints[2] - 2.0 * joints[1] + joints[0]) / (h * h),
    )
