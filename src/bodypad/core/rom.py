"""Range of motion: anatomical joint limits, clamping for display and flagging (paper §III-D, eq. 10, Fig. 7).

The paper builds the elbow position from shoulder angles, ``elbow = Rx(θx)·Ry(θy)·[0, 0, −l0]ᵀ``
(eq. 10), bounds those angles and drops poses outside the bounds as "not a human regular motion".
Here every limited joint compares the child segment with its parent segment, in the parent's frame:

* ``cone`` joints (shoulders, hips, neck, spine): the child's rest direction ``d`` (unit rest vector
  rotated by ``q_parent⁻¹ ⊗ q_child``) is described by its *elevation* (angle away from the rest
  direction, deg) and its *plane* (``atan2(side·d_y, d_x)``: 0 = flexion/forward, +90 = abduction
  (outwards; left for neck and spine), ±180 = extension, −90 = adduction). The largest allowed
  elevation is interpolated linearly in the plane between the four limits, so the allowed region is
  a smooth cone-like patch with no gimbal singularity (the arm overhead is elevation 180°, not a
  wrap-around of an Euler angle).
* ``hinge`` joints (elbows, knees): signed flexion ``atan2(sign·d_x, −d_z)`` (elbow: hand forward,
  ``sign = +1``; knee: ankle backward, ``sign = −1``) and lateral deviation ``asin(d_y)``, each
  within a range.

A pose outside its limits is *clamped* (the child is rotated by the smallest rotation that brings
``d`` back to the boundary, twist kept; the segments below it turn with it) and *flagged*. Axial twist is not limited.

Default limits (degrees) are the normal adult ranges of the American Academy of Orthopaedic
Surgeons, "Joint Motion: Method of Measuring and Recording" (1965), with the hinge minimum at −10° to
allow natural hyperextension; the paper's stricter shoulder values (90° flexion, 60° extension, 90°
abduction, 40° adduction) can be set in the body configuration. Pure numpy; batched over (..., 14, 4).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core import quat as Q
from bodypad.core.kinematics import rotate
from bodypad.core.skeleton import SEGMENT_INDEX

Array = NDArray[np.float64]

__all__ = ["JointLimit", "ROM_JOINTS", "DEFAULT_LIMITS", "RomResult", "joint_angles_deg", "apply_rom"]


@dataclass(frozen=True)
class JointLimit:
    """Limits of one joint, degrees.

    ``kind`` "cone": maximum elevation in the flexion / extension / abduction / adduction planes.
    ``kind`` "hinge": ``flexion_deg`` is (min, max) of the signed flexion, ``lateral_deg`` the largest
    absolute lateral deviation; the cone fields are unused.
    """

    kind: str
    flexion_deg: float | tuple[float, float]
    extension_deg: float = 0.0
    abduction_deg: float = 0.0
    adduction_deg: float = 0.0
    lateral_deg: float = 0.0


@dataclass(frozen=True)
class RomJoint:
    """Where a limited joint sits: parent and child segment, side sign (+1 left, −1 right), hinge sign."""

    name: str
    parent: str
    child: str
    side: float
    hinge_sign: float = 1.0


#: Limited joints in topological order (a parent is clamped before its child is evaluated).
ROM_JOINTS: tuple[RomJoint, ...] = (
    RomJoint("spine", "pelvis", "chest", 1.0),
    RomJoint("neck", "chest", "head", 1.0),
    RomJoint("left_shoulder", "left_clavicle", "left_upper_arm", 1.0),
    RomJoint("left_elbow", "left_upper_arm", "left_forearm", 1.0, 1.0),
    RomJoint("right_shoulder", "right_clavicle", "right_upper_arm", -1.0),
    RomJoint("right_elbow", "right_upper_arm", "right_forearm", -1.0, 1.0),
    RomJoint("left_hip", "left_pelvis", "left_thigh", 1.0),
    RomJoint("left_knee", "left_thigh", "left_shin", 1.0, -1.0),
    RomJoint("right_hip", "right_pelvis", "right_thigh", -1.0),
    RomJoint("right_knee", "right_thigh", "right_shin", -1.0, -1.0),
)
ROM_JOINT_NAMES = tuple(j.name for j in ROM_JOINTS)

_SHOULDER = JointLimit("cone", 180.0, extension_deg=60.0, abduction_deg=180.0, adduction_deg=50.0)
_ELBOW = JointLimit("hinge", (-10.0, 150.0), lateral_deg=30.0)
_HIP = JointLimit("cone", 125.0, extension_deg=30.0, abduction_deg=45.0, adduction_deg=30.0)
_KNEE = JointLimit("hinge", (-10.0, 150.0), lateral_deg=20.0)
#: Defaults per joint name (see the module docstring for the source).
DEFAULT_LIMITS: dict[str, JointLimit] = {
    "spine": JointLimit("cone", 90.0, extension_deg=30.0, abduction_deg=35.0, adduction_deg=35.0),
    "neck": JointLimit("cone", 60.0, extension_deg=60.0, abduction_deg=45.0, adduction_deg=45.0),
    "left_shoulder": _SHOULDER, "right_shoulder": _SHOULDER,
    "left_elbow": _ELBOW, "right_elbow": _ELBOW,
    "left_hip": _HIP, "right_hip": _HIP,
    "left_knee": _KNEE, "right_knee": _KNEE,
}

# For cone joints whose parent is the pelvis orientation, the stage passes that orientation in the
# "pelvis" slot; the segment "pelvis" does not exist in the 14 segments, so it is looked up here.
_UP = np.array([0.0, 0.0, 1.0])
_DOWN = np.array([0.0, 0.0, -1.0])


def _rest_dir(joint: RomJoint) -> Array:
    return _UP if joint.child in ("chest", "head") else _DOWN


def _parent_quat(segment_quat: Array, pelvis_quat: Array, name: str) -> Array:
    return pelvis_quat if name == "pelvis" else segment_quat[..., SEGMENT_INDEX[name], :]


def _cone_angles(d: Array, d0: Array, side: float) -> tuple[Array, Array]:
    elev = np.degrees(np.arccos(np.clip(np.sum(d * d0, axis=-1), -1.0, 1.0)))
    plane = np.degrees(np.arctan2(side * d[..., 1], d[..., 0]))
    return elev, plane


def _cone_max(limit: JointLimit, plane_deg: Array) -> Array:
    xs = [-180.0, -90.0, 0.0, 90.0, 180.0]
    ys = [limit.extension_deg, limit.adduction_deg, float(limit.flexion_deg),  # type: ignore[arg-type]
          limit.abduction_deg, limit.extension_deg]
    return np.interp(plane_deg, xs, ys)


def _hinge_angles(d: Array, sign: float) -> tuple[Array, Array]:
    flex = np.degrees(np.arctan2(sign * d[..., 0], -d[..., 2]))
    lat = np.degrees(np.arcsin(np.clip(d[..., 1], -1.0, 1.0)))
    return flex, lat


def joint_angles_deg(segment_quat: ArrayLike, pelvis_quat: ArrayLike | None = None) -> dict[str, tuple[Array, Array]]:
    """Per limited joint, its two angles in degrees, each of shape (...).

    Cone joints: (elevation, plane); hinge joints: (flexion, lateral). `segment_quat` (..., 14, 4);
    `pelvis_quat` (..., 4) the pelvis orientation (defaults to the left pelvis segment's).
    """
    quats = np.asarray(segment_quat, dtype=np.float64)
    pelvis = quats[..., SEGMENT_INDEX["left_pelvis"], :] if pelvis_quat is None else np.asarray(pelvis_quat, float)
    out = {}
    for j in ROM_JOINTS:
        d = _direction(quats, pelvis, j)
        kind = DEFAULT_LIMITS[j.name].kind
        out[j.name] = _cone_angles(d, _rest_dir(j), j.side) if kind == "cone" else _hinge_angles(d, j.hinge_sign)
    return out


def _direction(quats: Array, pelvis: Array, j: RomJoint) -> Array:
    rel = Q.multiply(Q.conjugate(_parent_quat(quats, pelvis, j.parent)), quats[..., SEGMENT_INDEX[j.child], :])
    return rotate(rel, _rest_dir(j))


@dataclass(frozen=True)
class RomResult:
    """Clamped segment orientations (..., 14, 4), flags per segment (..., 14) and per joint name (...)."""

    segment_quat: Array
    segment_flagged: NDArray[np.bool_]
    joint_flagged: dict[str, NDArray[np.bool_]]


_EPS_DEG = 1e-6
#: Segments carried along when a joint's child is clamped (the limb below keeps its shape).
_BELOW: dict[str, tuple[str, ...]] = {
    "chest": ("head", "left_clavicle", "right_clavicle", "left_upper_arm", "right_upper_arm", "left_forearm",
              "right_forearm"),
    "left_upper_arm": ("left_forearm",), "right_upper_arm": ("right_forearm",),
    "left_thigh": ("left_shin",), "right_thigh": ("right_shin",),
}
#: The two passes of `apply_rom`: joints whose parents are not clamped, then the rest.
_PASSES = (tuple(j for j in ROM_JOINTS if j.parent in ("pelvis", "left_clavicle", "right_clavicle", "left_pelvis",
                                                      "right_pelvis")),
           tuple(j for j in ROM_JOINTS if j.parent in ("chest", "left_upper_arm", "right_upper_arm", "left_thigh",
                                                      "right_thigh")))


def apply_rom(segment_quat: ArrayLike, limits: dict[str, JointLimit | None] | None = None,
              pelvis_quat: ArrayLike | None = None, clamp: bool = True) -> RomResult:
    """Check every limited joint; clamp out-of-range children back onto the limit (paper §III-D).

    `segment_quat` (..., 14, 4) segment to world; `limits` joint name -> `JointLimit` (missing names
    use `DEFAULT_LIMITS`; a name mapped to None is not limited); `pelvis_quat` (..., 4) the pelvis
    orientation (defaults to the left pelvis segment). A flagged segment is the child of a joint out
    of range. Parents are clamped before their children are checked. Returns a `RomResult`; the
    input is not modified.
    """
    quats = np.array(segment_quat, dtype=np.float64)
    pelvis = quats[..., SEGMENT_INDEX["left_pelvis"], :] if pelvis_quat is None else np.asarray(pelvis_quat, float)
    lim = dict(DEFAULT_LIMITS)
    lim.update(limits or {})
    seg_flag = np.zeros(quats.shape[:-1], dtype=bool)
    joint_flag: dict[str, NDArray[np.bool_]] = {}
    for joints in _PASSES:
        joints = tuple(j for j in joints if lim.get(j.name) is not None)
        if not joints:
            continue
        ext = np.concatenate([quats, np.broadcast_to(pelvis, quats.shape[:-2] + (4,))[..., None, :]], axis=-2)
        pidx = [len(SEGMENT_INDEX) if j.parent == "pelvis" else SEGMENT_INDEX[j.parent] for j in joints]
        cidx = [SEGMENT_INDEX[j.child] for j in joints]
        parent_q = ext[..., pidx, :]
        rel = Q.multiply(Q.conjugate(parent_q), quats[..., cidx, :])
        d_all = rotate(rel, np.array([_rest_dir(j) for j in joints]))
        targets = np.empty_like(d_all)
        bads = np.zeros(d_all.shape[:-1], dtype=bool)
        for k, j in enumerate(joints):
            limit = lim[j.name]
            assert limit is not None
            d = d_all[..., k, :]
            d0 = _rest_dir(j)
            if limit.kind == "cone":
                elev, plane = _cone_angles(d, d0, j.side)
                max_elev = _cone_max(limit, plane)
                bad = elev > max_elev + _EPS_DEG
                if not np.any(bad):  # the usual case: nothing to clamp, no target to build
                    targets[..., k, :] = d
                    bads[..., k] = bad
                    joint_flag[j.name] = np.asarray(bad)
                    continue
                perp = d - np.sum(d * d0, axis=-1, keepdims=True) * d0
                norm = np.linalg.norm(perp, axis=-1, keepdims=True)
                u = np.where(norm > 1e-9, perp / np.where(norm > 1e-9, norm, 1.0), np.array([1.0, 0.0, 0.0]))
                m = np.radians(max_elev)[..., None]
                target = np.cos(m) * d0 + np.sin(m) * u
            else:
                flex, lat = _hinge_angles(d, j.hinge_sign)
                lo, hi = limit.flexion_deg  # type: ignore[misc]
                f = np.clip(flex, lo, hi)
                la = np.clip(lat, -limit.lateral_deg, limit.lateral_deg)
                bad = (np.abs(f - flex) > _EPS_DEG) | (np.abs(la - lat) > _EPS_DEG)
                if not np.any(bad):
                    targets[..., k, :] = d
                    bads[..., k] = bad
                    joint_flag[j.name] = np.asarray(bad)
                    continue
                fr, lr = np.radians(f), np.radians(la)
                target = np.stack([j.hinge_sign * np.sin(fr) * np.cos(lr), np.sin(lr), -np.cos(fr) * np.cos(lr)],
                                  axis=-1)
            targets[..., k, :] = target
            bads[..., k] = bad
            joint_flag[j.name] = np.asarray(bad)
            seg_flag[..., cidx[k]] |= bad
        if clamp and np.any(bads):
            corr = Q.from_two_vectors(d_all, targets)  # in the parent frame
            # the same correction as a world rotation, carried to the child and the segments below it
            world = Q.multiply(Q.multiply(parent_q, corr), Q.conjugate(parent_q))
            world = np.where(bads[..., None], world, np.array([1.0, 0.0, 0.0, 0.0]))
            for k, j in enumerate(joints):
                idx = [cidx[k]] + [SEGMENT_INDEX[n] for n in _BELOW.get(j.child, ())]
                quats[..., idx, :] = Q.normalize(Q.multiply(world[..., k:k + 1, :], quats[..., idx, :]))
    return RomResult(quats, seg_flag, joint_flag)


def with_overrides(base: JointLimit, **degrees: float | tuple[float, float]) -> JointLimit:
    """A copy of `base` with some limits replaced (body configuration overrides)."""
    return replace(base, **degrees)
