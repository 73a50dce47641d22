"""Forward kinematics from the root and inverse kinematics up a planted leg (paper eq. 6-9).

Forward (eq. 6-8): ``P_child = P_parent + Q_S ⊗ V_S ⊗ Q_S⁻¹`` from the pelvis outwards
(`bodypad.core.skeleton.forward_kinematics`). Inverse (eq. 9, sign as written out in the paper
notes): ``P_parent = P_child − Q_S ⊗ V_S ⊗ Q_S⁻¹`` from the support ankle up to the pelvis, so that
the pelvis (the root) is placed by the planted foot and the model walks (paper §III-F, Fig. 8).

Positions are metres, world frame (z up); quaternions scalar-first (w, x, y, z), segment to world;
rest vectors (14, 3) metres in the body frame (`Skeleton.rest_vectors_m`). Numpy over (..., 14, ...)
arrays; `relative_joints` is the per-tick twin of `joints_from_offsets` on plain floats
(`bodypad.core.scalar`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core import scalar
from bodypad.core.quat import rotate
from bodypad.core.skeleton import (
    JOINT_INDEX,
    ROOT_JOINT,
    SEGMENT_CHILD_JOINT,
    SEGMENT_INDEX,
    SEGMENT_PARENT_JOINT,
    SEGMENTS,
    forward_kinematics,
)

Array = NDArray[np.float64]

__all__ = ["SIDES", "leg_chain", "chain_to_root", "inverse_kinematics", "joints_from_support", "forward_kinematics",
           "forward_from_offsets", "joints_from_offsets", "relative_joints", "JOINT_PATHS"]


def _joint_paths() -> Array:
    """(15, 14) 0/1: entry [j, s] is 1 when segment s lies on the path from the root to joint j."""
    paths = np.zeros((len(SEGMENTS) + 1, len(SEGMENTS)))
    for s, (parent, child) in enumerate(zip(SEGMENT_PARENT_JOINT, SEGMENT_CHILD_JOINT, strict=True)):
        paths[child] = paths[parent]  # segments are listed parents first
        paths[child, s] = 1.0
    return paths


#: Joint j relative to the root is ``JOINT_PATHS[j] @ offsets``: eq. (8) summed along the tree.
JOINT_PATHS = _joint_paths()
JOINT_PATHS.flags.writeable = False


def joints_from_offsets(offsets_m: ArrayLike) -> Array:
    """Every joint relative to the root (the pelvis joint at 0) from rotated segment vectors
    ``Q_S ⊗ V_S ⊗ Q_S⁻¹`` (..., 14, 3): eq. (8) as one matrix product; returns (..., 15, 3)."""
    return np.matmul(JOINT_PATHS, np.asarray(offsets_m, dtype=np.float64))


#: Segments parents first, as (segment, parent joint, child joint): eq. (8) joint by joint.
_TREE = tuple(zip(range(len(SEGMENTS)), SEGMENT_PARENT_JOINT.tolist(), SEGMENT_CHILD_JOINT.tolist(), strict=True))
_N_JOINTS = len(SEGMENTS) + 1


def relative_joints(offsets_m: Sequence[Sequence[float]]) -> list[scalar.Vec3]:
    """`joints_from_offsets` of one pose on plain floats: the 15 joints relative to the root (the pelvis
    joint at 0), metres, from the 14 rotated segment vectors ``Q_S ⊗ V_S ⊗ Q_S⁻¹``, each segment's vector
    added to its parent joint from the root outwards (eq. 8). Equal to `joints_from_offsets` to rounding."""
    joints: list[scalar.Vec3] = [(0.0, 0.0, 0.0)] * _N_JOINTS
    for s, parent, child in _TREE:
        px, py, pz = joints[parent]
        ox, oy, oz = offsets_m[s]
        joints[child] = (px + ox, py + oy, pz + oz)
    return joints


def forward_from_offsets(pelvis_m: ArrayLike, offsets_m: ArrayLike) -> Array:
    """Eq. (8) from already rotated segment vectors ``Q_S ⊗ V_S ⊗ Q_S⁻¹`` (..., 14, 3); returns (..., 15, 3)."""
    return joints_from_offsets(offsets_m) + np.asarray(pelvis_m, dtype=np.float64)[..., None, :]

SIDES = ("left", "right")


def leg_chain(side: str) -> tuple[str, ...]:
    """Segment names from the `side` ankle up to the pelvis: shin, thigh, pelvis segment."""
    if side not in SIDES:
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    return (f"{side}_shin", f"{side}_thigh", f"{side}_pelvis")


def chain_to_root(joint: str) -> tuple[str, ...]:
    """Segment names on the path from `joint` up to the root joint (pelvis), nearest first."""
    by_child = {s.child: s for s in SEGMENTS}
    out = []
    while joint != ROOT_JOINT:
        seg = by_child[joint]
        out.append(seg.name)
        joint = seg.parent
    return tuple(out)


def inverse_kinematics(joint: str, joint_m: ArrayLike, segment_quat: ArrayLike, rest_vectors_m: ArrayLike) -> Array:
    """Root (pelvis) position from the position of `joint`, walking up the chain (paper eq. 9).

    ``P_parent = P_child − Q_S ⊗ V_S ⊗ Q_S⁻¹`` for every segment from `joint` up to the pelvis.
    `joint_m` (..., 3) metres; `segment_quat` (..., 14, 4); `rest_vectors_m` (14, 3). Returns (..., 3).
    """
    p = np.array(joint_m, dtype=np.float64)
    quats = np.asarray(segment_quat, dtype=np.float64)
    rest = np.asarray(rest_vectors_m, dtype=np.float64)
    for name in chain_to_root(joint):
        s = SEGMENT_INDEX[name]
        p = p - rotate(quats[..., s, :], rest[s])
    return p


def joints_from_support(support_joint: str, support_m: ArrayLike, segment_quat: ArrayLike,
                        rest_vectors_m: ArrayLike) -> Array:
    """All 15 joints (..., 15, 3) with `support_joint` held at `support_m` (..., 3): IK to the root, then FK.

    The support joint comes out exactly at `support_m` (up to rounding): FK retraces the IK chain.
    """
    pelvis = inverse_kinematics(support_joint, support_m, segment_quat, rest_vectors_m)
    joints = forward_kinematics(pelvis, segment_quat, rest_vectors_m)
    joints[..., JOINT_INDEX[support_joint], :] = support_m
    return joints
