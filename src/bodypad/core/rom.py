"""Range of motion: anatomical joint limits, clamping for display and flagging (paper §III-D, eq. 10, Fig. 7).

The paper builds the elbow position from shoulder angles, ``elbow = Rx(θx)·Ry(θy)·[0, 0, −l0]ᵀ``
(eq. 10), bounds those angles and drops poses outside the bounds as "not a human regular motion".
Here every limited joint compares the child segment with its parent segment, in the parent's frame
(``rel = q_parent⁻¹ ⊗ q_child``):

* ``cone`` joints (shoulders, hips, neck, spine): the child's rest direction ``d`` (unit rest vector
  rotated by ``rel``) is described by its *elevation* (angle away from the rest direction, deg) and
  its *plane* (``atan2(side·d_y, d_x)``: 0 = flexion/forward, +90 = abduction (outwards; left for
  neck and spine), ±180 = extension, −90 = adduction). The largest allowed elevation is interpolated
  linearly in the plane between the four limits, so the allowed region is a smooth cone-like patch
  with no gimbal singularity (the arm overhead is elevation 180°, not a wrap-around of an Euler angle).
* ``hinge`` joints (elbows, knees): signed flexion ``atan2(sign·d_x, −d_z)`` (elbow: hand forward,
  ``sign = +1``; knee: ankle backward, ``sign = −1``) and lateral deviation ``asin(d_y)``, each
  within a range.
* *twist* (axial rotation about the child's long axis, any joint with ``twist_deg``): the twist part
  of the swing-twist split ``rel = swing ⊗ twist`` about the child's rest direction ``d0``, i.e.
  ``2·atan2(rel_xyz·d0, rel_w)``, signed ``side·twist``: positive is internal (medial) rotation for
  the shoulder and hip, pronation for the elbow (forearm against upper arm), a turn to the left for
  the neck and spine; 0 is the N-pose (palms facing the thighs, toes forward). It is checked only
  while the child points within `TWIST_MAX_ELEVATION_DEG` of its rest direction: towards 180° the
  split is ill-conditioned (the arm straight overhead has no well-defined axial angle).

A pose outside its limits is *clamped* and *flagged*. A direction out of range: the child is
rotated by the smallest rotation that brings ``d`` back to the boundary, twist kept; a twist out of
range: the child is turned about its own long axis back to the limit (``d`` kept). The segments
below the child turn with it (the limb below keeps its shape).

Default limits (degrees) are the normal adult ranges of the American Academy of Orthopaedic
Surgeons, "Joint Motion: Method of Measuring and Recording" (1965), as tabulated in C. C. Norkin and
D. J. White, "Measurement of Joint Motion: A Guide to Goniometry" (F. A. Davis, 4th ed. 2009,
appendix A), with the hinge minimum at −10° to allow natural hyperextension. Axial rotation: forearm
80° pronation / 80° supination, hip 45° internal / 45° external, cervical rotation 80° each way,
thoracolumbar rotation 45° each way; knees are not limited in twist. The shoulder's AAOS rotation
(70° internal / 90° external, `SHOULDER_TWIST_AAOS_DEG`) is *not* a default: it is measured with
the arm abducted 90°, and the swing-twist axial angle of a freely swinging arm differs from it
(Codman's paradox): real walking and hopping (the CMU clips of ``bench/skeleton.py``) reach 80–100°
of "internal rotation" in this decomposition, and clamping them made the reconstruction worse. Set
it per joint in the body configuration (``twist_deg: [-90, 70]``) to have it. The paper's stricter
shoulder values (90° flexion, 60° extension, 90° abduction, 40° adduction) can be set there too.
Pure numpy; batched over (..., 14, 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core import quat as Q
from bodypad.core.quat import rotate
from bodypad.core.skeleton import SEGMENT_INDEX

Array = NDArray[np.float64]

__all__ = ["JointLimit", "ROM_JOINTS", "DEFAULT_LIMITS", "RomResult", "RomTable", "compile_limits",
           "joint_angles_deg", "twist_angles_deg", "apply_rom", "frame_in_range", "TWIST_MAX_ELEVATION_DEG",
           "SHOULDER_TWIST_AAOS_DEG"]

#: The twist of a joint is limited only while its child is within this angle of its rest direction.
TWIST_MAX_ELEVATION_DEG = 150.0


@dataclass(frozen=True)
class JointLimit:
    """Limits of one joint, degrees.

    ``kind`` "cone": maximum elevation in the flexion / extension / abduction / adduction planes.
    ``kind`` "hinge": ``flexion_deg`` is (min, max) of the signed flexion, ``lateral_deg`` the largest
    absolute lateral deviation; the cone fields are unused. ``twist_deg`` (min, max) of the signed
    axial rotation (module docstring), or None for no twist limit.
    """

    kind: str
    flexion_deg: float | tuple[float, float]
    extension_deg: float = 0.0
    abduction_deg: float = 0.0
    adduction_deg: float = 0.0
    lateral_deg: float = 0.0
    twist_deg: tuple[float, float] | None = None


@dataclass(frozen=True)
class RomJoint:
    """Where a limited joint sits: parent and child segment, side sign (+1 left, −1 right), hinge sign."""

    name: str
    parent: str
    child: str
    side: float
    hinge_sign: float = 1.0


#: Limited joints in topological order (a parent is clamped before its child).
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

#: AAOS shoulder rotation (90° external, 70° internal): not a default (module docstring); set it with
#: ``twist_deg`` in the body configuration.
SHOULDER_TWIST_AAOS_DEG = (-90.0, 70.0)
_SHOULDER = JointLimit("cone", 180.0, extension_deg=60.0, abduction_deg=180.0, adduction_deg=50.0)
_ELBOW = JointLimit("hinge", (-10.0, 150.0), lateral_deg=30.0, twist_deg=(-80.0, 80.0))
_HIP = JointLimit("cone", 125.0, extension_deg=30.0, abduction_deg=45.0, adduction_deg=30.0, twist_deg=(-45.0, 45.0))
_KNEE = JointLimit("hinge", (-10.0, 150.0), lateral_deg=20.0)
#: Defaults per joint name (see the module docstring for the source).
DEFAULT_LIMITS: dict[str, JointLimit] = {
    "spine": JointLimit("cone", 90.0, extension_deg=30.0, abduction_deg=35.0, adduction_deg=35.0,
                        twist_deg=(-45.0, 45.0)),
    "neck": JointLimit("cone", 60.0, extension_deg=60.0, abduction_deg=45.0, adduction_deg=45.0,
                       twist_deg=(-80.0, 80.0)),
    "left_shoulder": _SHOULDER, "right_shoulder": _SHOULDER,
    "left_elbow": _ELBOW, "right_elbow": _ELBOW,
    "left_hip": _HIP, "right_hip": _HIP,
    "left_knee": _KNEE, "right_knee": _KNEE,
}

_UP = np.array([0.0, 0.0, 1.0])
_DOWN = np.array([0.0, 0.0, -1.0])
_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
_EPS_DEG = 1e-6
#: The "pelvis" parent (the spine's) is not one of the 14 segments: it sits in slot 14 of the
#: segments extended by the pelvis orientation.
_PELVIS_SLOT = len(SEGMENT_INDEX)
#: Segments carried along when a joint's child is clamped (the limb below keeps its shape).
_BELOW: dict[str, tuple[str, ...]] = {
    "chest": ("head", "left_clavicle", "right_clavicle", "left_upper_arm", "right_upper_arm", "left_forearm",
              "right_forearm"),
    "left_upper_arm": ("left_forearm",), "right_upper_arm": ("right_forearm",),
    "left_thigh": ("left_shin",), "right_thigh": ("right_shin",),
}


def _rest_dir(joint: RomJoint) -> Array:
    return _UP if joint.child in ("chest", "head") else _DOWN


@dataclass(frozen=True, eq=False)
class RomTable:
    """Limits compiled into index and limit arrays over the limited joints (`compile_limits`)."""

    joints: tuple[RomJoint, ...]
    limits: tuple[JointLimit, ...]
    names: tuple[str, ...]
    parent: NDArray[np.intp]      # (J,) parent slot in the segments extended by the pelvis
    child: NDArray[np.intp]       # (J,) child segment
    d0: Array                     # (J, 3) rest directions
    side: Array                   # (J,)
    cone: NDArray[np.intp]        # positions of the cone joints in `joints`
    cone_ys: Array                # (Jc, 5) max elevation at planes -180, -90, 0, 90, 180
    hinge: NDArray[np.intp]       # positions of the hinge joints
    hinge_sign: Array             # (Jh,)
    hinge_lo: Array
    hinge_hi: Array
    hinge_lat: Array
    twist: NDArray[np.intp]       # positions of the joints with a twist limit
    twist_lo: Array               # (Jt,)
    twist_hi: Array
    carried: tuple[tuple[int, ...], ...]  # per joint: child and the segments below it
    #: per joint, plain floats for `frame_in_range` (`_scalar_joint`): (parent slot, child, d0_z, side,
    #: is a cone, limits, for a cone the cosine of an elevation inside every plane's limit, twist range or None)
    scalar: tuple[tuple[Any, ...], ...] = ()


def compile_limits(limits: dict[str, JointLimit | None] | None = None) -> RomTable:
    """A `RomTable` for `limits` (joint name -> `JointLimit`; missing names use `DEFAULT_LIMITS`,
    a name mapped to None is not limited). Build it once and pass it to `apply_rom` per tick."""
    lim: dict[str, JointLimit | None] = dict(DEFAULT_LIMITS)
    lim.update(limits or {})
    pairs = [(j, li) for j in ROM_JOINTS if (li := lim.get(j.name)) is not None]
    joints = tuple(j for j, _ in pairs)
    chosen = tuple(li for _, li in pairs)
    kinds = [li.kind for li in chosen]
    cone = np.array([k for k, kind in enumerate(kinds) if kind == "cone"], dtype=np.intp)
    hinge = np.array([k for k, kind in enumerate(kinds) if kind == "hinge"], dtype=np.intp)
    twist = np.array([k for k, li in enumerate(chosen) if li.twist_deg is not None], dtype=np.intp)
    cone_lims = [chosen[k] for k in cone]
    hinge_lims = [chosen[k] for k in hinge]
    return RomTable(
        joints=joints, limits=chosen, names=tuple(j.name for j in joints),
        parent=np.array([_PELVIS_SLOT if j.parent == "pelvis" else SEGMENT_INDEX[j.parent] for j in joints],
                        dtype=np.intp),
        child=np.array([SEGMENT_INDEX[j.child] for j in joints], dtype=np.intp),
        d0=np.array([_rest_dir(j) for j in joints]).reshape(-1, 3),
        side=np.array([j.side for j in joints]),
        cone=cone,
        cone_ys=np.array([[li.extension_deg, li.adduction_deg, float(li.flexion_deg),  # type: ignore[arg-type]
                           li.abduction_deg, li.extension_deg] for li in cone_lims]).reshape(-1, 5),
        hinge=hinge,
        hinge_sign=np.array([joints[k].hinge_sign for k in hinge]),
        hinge_lo=np.array([li.flexion_deg[0] for li in hinge_lims]),  # type: ignore[index]
        hinge_hi=np.array([li.flexion_deg[1] for li in hinge_lims]),  # type: ignore[index]
        hinge_lat=np.array([li.lateral_deg for li in hinge_lims]),
        twist=twist,
        twist_lo=np.array([chosen[k].twist_deg[0] for k in twist]),  # type: ignore[index]
        twist_hi=np.array([chosen[k].twist_deg[1] for k in twist]),  # type: ignore[index]
        carried=tuple((SEGMENT_INDEX[j.child], *(SEGMENT_INDEX[n] for n in _BELOW.get(j.child, ()))) for j in joints),
        scalar=tuple(_scalar_joint(j, li) for j, li in zip(joints, chosen, strict=True)),
    )


#: Margin (deg) below a cone's smallest limit within which `frame_in_range` skips the plane.
_CONE_ACCEPT_MARGIN_DEG = 1e-3


def _scalar_joint(j: RomJoint, li: JointLimit) -> tuple[Any, ...]:
    """One joint's entry of `RomTable.scalar`, with the bounds of `apply_rom`'s comparisons
    (``limit ± _EPS_DEG``) precomputed: cone limits as (value, slope to the next plane) per plane
    interval and the cosine of an elevation below every plane's limit; hinge (sign, min, max, lateral)."""
    parent = _PELVIS_SLOT if j.parent == "pelvis" else SEGMENT_INDEX[j.parent]
    twist = None if li.twist_deg is None else (li.twist_deg[0] - _EPS_DEG, li.twist_deg[1] + _EPS_DEG)
    if li.kind == "cone":
        ys = (li.extension_deg, li.adduction_deg, float(li.flexion_deg),  # type: ignore[arg-type]
              li.abduction_deg, li.extension_deg)
        smallest = min(ys) - _CONE_ACCEPT_MARGIN_DEG
        accept = math.cos(math.radians(smallest)) if smallest > _CONE_ACCEPT_MARGIN_DEG else 2.0
        lim: tuple[Any, ...] = tuple((ys[k], ys[k + 1] - ys[k]) for k in range(4))
        return parent, SEGMENT_INDEX[j.child], float(_rest_dir(j)[2]), j.side, True, lim, accept, twist
    lo, hi = li.flexion_deg  # type: ignore[misc]
    lim = (j.hinge_sign, lo - _EPS_DEG, hi + _EPS_DEG, li.lateral_deg + _EPS_DEG)
    return parent, SEGMENT_INDEX[j.child], float(_rest_dir(j)[2]), j.side, False, lim, 2.0, twist


_DEFAULT_TABLE = compile_limits()
_ALL_TABLE = compile_limits({name: DEFAULT_LIMITS[name] for name in ROM_JOINT_NAMES})


def _clip(x: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> Array:
    """`np.clip` without its wrapper's overhead (these arrays are tiny)."""
    return np.minimum(np.maximum(x, lo), hi)


def _cone_angles(d: Array, d0: Array, side: ArrayLike) -> tuple[Array, Array]:
    elev = np.degrees(np.arccos(_clip(np.sum(d * d0, axis=-1), -1.0, 1.0)))
    plane = np.degrees(np.arctan2(np.multiply(side, d[..., 1]), d[..., 0]))
    return elev, plane


def _cone_max(ys: Array, plane_deg: Array) -> Array:
    """Largest elevation (deg) at `plane_deg` (..., Jc), linear between the limits `ys` (Jc, 5) at
    planes −180, −90, 0, 90, 180 (`np.interp` per joint)."""
    pos = (plane_deg + 180.0) / 90.0
    k = _clip(np.floor(pos), 0, 3).astype(np.intp)
    flat = k + 5 * np.arange(ys.shape[0])  # index into ys.ravel(): row r, column k
    y0 = ys.ravel()[flat]
    return y0 + (pos - k) * (ys.ravel()[flat + 1] - y0)


def _hinge_angles(d: Array, sign: ArrayLike) -> tuple[Array, Array]:
    flex = np.degrees(np.arctan2(np.multiply(sign, d[..., 0]), -d[..., 2]))
    lat = np.degrees(np.arcsin(_clip(d[..., 1], -1.0, 1.0)))
    return flex, lat


def _twist_deg(rel: Array, d0: Array, side: ArrayLike) -> Array:
    """Signed twist (deg, in [−180, 180)) of relative rotations (..., 4) about `d0` (module docstring)."""
    t = 2.0 * np.arctan2(np.sum(rel[..., 1:] * d0, axis=-1), rel[..., 0])
    return np.degrees((t + np.pi) % (2.0 * np.pi) - np.pi) * side


def _relative(quats: Array, pelvis: Array, table: RomTable) -> Array:
    if quats.ndim == 2:  # one frame, the per-tick case
        ext = np.concatenate([quats, pelvis.reshape(1, 4)])
    else:
        ext = np.concatenate([quats, np.broadcast_to(pelvis, quats.shape[:-2] + (4,))[..., None, :]], axis=-2)
    return Q.multiply(Q.conjugate(ext[..., table.parent, :]), quats[..., table.child, :])


def _pelvis(quats: Array, pelvis_quat: ArrayLike | None) -> Array:
    return quats[..., SEGMENT_INDEX["left_pelvis"], :] if pelvis_quat is None else np.asarray(pelvis_quat, float)


def joint_angles_deg(segment_quat: ArrayLike, pelvis_quat: ArrayLike | None = None) -> dict[str, tuple[Array, Array]]:
    """Per limited joint, its two angles in degrees, each of shape (...).

    Cone joints: (elevation, plane); hinge joints: (flexion, lateral). `segment_quat` (..., 14, 4);
    `pelvis_quat` (..., 4) the pelvis orientation (defaults to the left pelvis segment's).
    """
    quats = np.asarray(segment_quat, dtype=np.float64)
    t = _ALL_TABLE
    d = rotate(_relative(quats, _pelvis(quats, pelvis_quat), t), t.d0)
    out = {}
    for k, j in enumerate(t.joints):
        dk = d[..., k, :]
        out[j.name] = _cone_angles(dk, t.d0[k], j.side) if t.limits[k].kind == "cone" else \
            _hinge_angles(dk, j.hinge_sign)
    return out


def twist_angles_deg(segment_quat: ArrayLike, pelvis_quat: ArrayLike | None = None) -> dict[str, Array]:
    """Per limited joint, its signed axial twist in degrees (module docstring), shape (...)."""
    quats = np.asarray(segment_quat, dtype=np.float64)
    t = _ALL_TABLE
    tw = _twist_deg(_relative(quats, _pelvis(quats, pelvis_quat), t), t.d0, t.side)
    return {j.name: tw[..., k] for k, j in enumerate(t.joints)}


@dataclass(frozen=True)
class RomResult:
    """Clamped segment orientations (..., 14, 4), flags per segment (..., 14) and per joint name (...)."""

    segment_quat: Array
    segment_flagged: NDArray[np.bool_]
    joint_flagged: dict[str, NDArray[np.bool_]]


_MIN_TWIST_COS = math.cos(math.radians(TWIST_MAX_ELEVATION_DEG))
#: ``math.degrees(x)`` is ``x * _RAD_TO_DEG``.
_RAD_TO_DEG = 180.0 / math.pi
_TWO_PI = 2.0 * math.pi


def frame_in_range(quats: list[Any], table: RomTable) -> bool:
    """True when every joint of one frame is inside its limits: the checks of `apply_rom` in plain
    floats (a few times faster than array operations on ten joints). `quats` the 14 segments and
    the pelvis (slot 14), each a sequence of 4 floats. Any doubt goes to `apply_rom`'s array path,
    which decides. A cone joint whose elevation is below its smallest limit (less a margin) is inside
    whatever its plane, which is then not computed."""
    acos, atan2, asin, pi = math.acos, math.atan2, math.asin, math.pi
    r2d = _RAD_TO_DEG
    eps = _EPS_DEG
    for parent, child, d0z, side, cone, lim, accept, twist in table.scalar:
        pw, px, py, pz = quats[parent]
        cw, cx, cy, cz = quats[child]
        # rel = parent* ⊗ child
        w = pw * cw + px * cx + py * cy + pz * cz
        x = pw * cx - px * cw - py * cz + pz * cy
        y = pw * cy + px * cz - py * cw - pz * cx
        z = pw * cz - px * cy + py * cx - pz * cw
        # d = rel ⊗ (0, 0, d0z) ⊗ rel*: the third column of rel's rotation matrix, times d0z
        dz = (1.0 - 2.0 * (x * x + y * y)) * d0z
        cos_elev = dz * d0z
        if cone:
            if not cos_elev >= accept:
                dx, dy = 2.0 * (x * z + w * y) * d0z, 2.0 * (y * z - w * x) * d0z
                elev = acos(-1.0 if cos_elev < -1.0 else 1.0 if cos_elev > 1.0 else cos_elev) * r2d
                pos = (atan2(side * dy, dx) * r2d + 180.0) / 90.0
                k = int(pos)  # floor: pos >= 0 up to rounding (-tiny truncates to 0 as the clip would)
                if k > 3:
                    k = 3
                y0, slope = lim[k]
                if elev > y0 + (pos - k) * slope + eps:
                    return False
        else:
            sign, lo, hi, lat_max = lim
            dx, dy = 2.0 * (x * z + w * y) * d0z, 2.0 * (y * z - w * x) * d0z
            flex = atan2(sign * dx, -dz) * r2d
            lat = asin(-1.0 if dy < -1.0 else 1.0 if dy > 1.0 else dy) * r2d
            if not (lo <= flex <= hi and abs(lat) <= lat_max):
                return False
        if twist is not None and cos_elev >= _MIN_TWIST_COS:
            t = 2.0 * atan2(z * d0z, w)
            tw = ((t + pi) % _TWO_PI - pi) * r2d * side
            if not (twist[0] <= tw <= twist[1]):
                return False
    return True


def apply_rom(segment_quat: ArrayLike, limits: dict[str, JointLimit | None] | RomTable | None = None,
              pelvis_quat: ArrayLike | None = None, clamp: bool = True) -> RomResult:
    """Check every limited joint; clamp out-of-range children back onto the limit (paper §III-D).

    `segment_quat` (..., 14, 4) segment to world; `limits` joint name -> `JointLimit` (missing names
    use `DEFAULT_LIMITS`; a name mapped to None is not limited) or a `compile_limits` table;
    `pelvis_quat` (..., 4) the pelvis orientation (defaults to the left pelvis segment). A flagged
    segment is the child of a joint out of range. Every joint is checked at once (a clamp carries the
    segments below along, so no joint's relative rotation depends on its ancestors' clamps); clamps
    are then applied parents first. Returns a `RomResult`; the input is not modified.
    """
    table = limits if isinstance(limits, RomTable) else (_DEFAULT_TABLE if limits is None else compile_limits(limits))
    quats = np.array(segment_quat, dtype=np.float64)
    pelvis = _pelvis(quats, pelvis_quat)
    if quats.ndim == 2 and frame_in_range([*quats.tolist(), pelvis.tolist()], table):  # the usual tick
        return RomResult(quats, np.zeros(len(quats), dtype=bool), dict.fromkeys(table.names, np.False_))
    lead = quats.shape[:-2]
    n = len(table.joints)
    seg_flag = np.zeros(quats.shape[:-1], dtype=bool)
    if n == 0:
        return RomResult(quats, seg_flag, {})
    rel = _relative(quats, pelvis, table)                     # (..., J, 4)
    d = rotate(rel, table.d0)                                 # (..., J, 3)
    cos_elev = np.sum(d * table.d0, axis=-1)
    bad_dir = np.zeros(lead + (n,), dtype=bool)
    cone, hinge = table.cone, table.hinge
    if cone.size:
        dc = d[..., cone, :]
        elev, plane = _cone_angles(dc, table.d0[cone], table.side[cone])
        max_elev = _cone_max(table.cone_ys, plane)
        bad_dir[..., cone] = elev > max_elev + _EPS_DEG
    if hinge.size:
        flex, lat = _hinge_angles(d[..., hinge, :], table.hinge_sign)
        f = _clip(flex, table.hinge_lo, table.hinge_hi)
        la = _clip(lat, -table.hinge_lat, table.hinge_lat)
        bad_dir[..., hinge] = (np.abs(f - flex) > _EPS_DEG) | (np.abs(la - lat) > _EPS_DEG)
    bad = bad_dir.copy()
    tw_k = table.twist
    if tw_k.size:
        tw = _twist_deg(rel[..., tw_k, :], table.d0[tw_k], table.side[tw_k])
        checked = cos_elev[..., tw_k] >= np.cos(np.radians(TWIST_MAX_ELEVATION_DEG))
        bad[..., tw_k] |= checked & ((tw < table.twist_lo - _EPS_DEG) | (tw > table.twist_hi + _EPS_DEG))
    seg_flag[..., table.child] = bad
    joint_flag = {j.name: bad[..., k] for k, j in enumerate(table.joints)}
    if clamp and bad.any():
        targets = d.copy()
        if cone.size and bad_dir[..., cone].any():
            d0c = table.d0[cone]
            dc = d[..., cone, :]
            perp = dc - cos_elev[..., cone, None] * d0c
            norm = np.linalg.norm(perp, axis=-1, keepdims=True)
            u = np.where(norm > 1e-9, perp / np.where(norm > 1e-9, norm, 1.0), np.array([1.0, 0.0, 0.0]))
            m = np.radians(max_elev)[..., None]
            targets[..., cone, :] = np.where(bad_dir[..., cone, None], np.cos(m) * d0c + np.sin(m) * u, dc)
        if hinge.size and bad_dir[..., hinge].any():
            fr, lr = np.radians(f), np.radians(la)
            ht = np.stack([table.hinge_sign * np.sin(fr) * np.cos(lr), np.sin(lr), -np.cos(fr) * np.cos(lr)], axis=-1)
            targets[..., hinge, :] = np.where(bad_dir[..., hinge, None], ht, d[..., hinge, :])
        _clamp(quats, pelvis, table, rel, d, targets, bad_dir, bad)
    return RomResult(quats, seg_flag, joint_flag)


def _clamp(quats: Array, pelvis: Array, table: RomTable, rel: Array, d: Array, targets: Array,
           bad_dir: NDArray[np.bool_], bad: NDArray[np.bool_]) -> None:
    """Clamp in place, parents first: direction back to the boundary, then twist back into its range.

    Each correction is a world rotation about the joint applied to the child and the segments below
    it, computed with the parent as already clamped."""
    twist_pos = {int(k): i for i, k in enumerate(table.twist)}
    min_cos = np.cos(np.radians(TWIST_MAX_ELEVATION_DEG))
    for k, j in enumerate(table.joints):
        if not bad[..., k].any():
            continue
        idx = list(table.carried[k])
        p = table.parent[k]
        parent_q = pelvis if p == _PELVIS_SLOT else quats[..., p, :]
        rel_k = rel[..., k, :]
        if bad_dir[..., k].any():
            corr = Q.from_two_vectors(d[..., k, :], targets[..., k, :])  # in the parent frame
            corr = np.where(bad_dir[..., k, None], corr, _IDENTITY)
            world = Q.multiply(Q.multiply(parent_q, corr), Q.conjugate(parent_q))
            quats[..., idx, :] = Q.normalize(Q.multiply(world[..., None, :], quats[..., idx, :]))
            rel_k = Q.multiply(corr, rel_k)
        i = twist_pos.get(k)
        if i is None:
            continue
        d0 = table.d0[k]
        tw = _twist_deg(rel_k, d0, j.side)
        checked = np.sum(rotate(rel_k, d0) * d0, axis=-1) >= min_cos
        delta = np.where(checked, _clip(tw, table.twist_lo[i], table.twist_hi[i]) - tw, 0.0)
        if not np.any(np.abs(delta) > _EPS_DEG):
            continue
        # turn the child about its own long axis: child ⊗ R(d0, δ) = W ⊗ child with W in the world
        half = np.radians(delta * j.side)[..., None] / 2.0
        local = np.concatenate([np.cos(half), np.sin(half) * d0], axis=-1)
        child_q = quats[..., table.child[k], :]
        world = Q.multiply(Q.multiply(child_q, local), Q.conjugate(child_q))
        quats[..., idx, :] = Q.normalize(Q.multiply(world[..., None, :], quats[..., idx, :]))


def with_overrides(base: JointLimit, **degrees: Any) -> JointLimit:
    """A copy of `base` with some limits replaced (body configuration overrides)."""
    return replace(base, **degrees)
