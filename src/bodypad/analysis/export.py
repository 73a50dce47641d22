"""Writing pose tracks as BVH (for Blender and other mocap tools) and as CSV, and reading the CSV back.

BVH (Biovision Hierarchy; Meredith & Maddock, "Motion capture file formats explained", University
of Sheffield, 2001): a ``HIERARCHY`` of joints with ``OFFSET`` s from their parent (in the parent's
frame) and ``CHANNELS``, then ``MOTION`` with one line of channel values per frame at a fixed
``Frame Time``. A joint's local rotation is the product of its rotation channels in the order
listed, ``Zrotation Xrotation Yrotation`` -> ``R = Rz·Rx·Ry`` (intrinsic), degrees; its global pose
``G_j = G_parent · Translate(offset) · R_j``.

The hierarchy has one BVH joint per bodypad segment, named after the segment and placed at the
segment's parent joint (so a tool that draws a bone from a joint to its child draws the segment),
under a root ``pelvis`` carrying the root translation and the pelvis orientation (the
``left_pelvis`` segment, rigid with the pelvis). A joint's ``OFFSET`` is its parent segment's rest
vector (`Skeleton.rest_vectors_m`); the three segments leaving the pelvis sit at offset zero; a
segment ending in a leaf joint (head, wrists, ankles) carries it as its ``End Site``. Channel values
are each segment's orientation relative to its parent's, so forward kinematics of the file gives
back the paper's eq. (6)-(8) joint positions exactly (to the printed precision).

Axes: BVH tools expect y up, so bodypad's world (x forward, y left, z up) is written as
``(x_bvh, y_bvh, z_bvh) = (y, z, x)`` (a proper rotation: the character faces +z, y is up).
Lengths are written in centimetres by default (``units="m"`` for metres).

Euler angles are continuous from frame to frame (each channel unwrapped by 360°), so tools that
interpolate channels do not spin; at the ZXY order's singularity (a local X rotation of ±90°)
the split between Z and Y is arbitrary but the rotation, hence every position, is exact.

CSV: one row per frame, ``t_s``, then ``{joint}_x_m, _y_m, _z_m`` for the 15 joints (world z-up,
metres) and ``{segment}_qw, _qx, _qy, _qz`` for the 14 segments (scalar-first, segment->world); a
first comment line names the frame and units. `bodypad.analysis.track` writes and reads it (`write_csv`, `read_csv`).
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from bodypad.analysis.errors import AnalysisError
from bodypad.analysis.track import PoseTrack
from bodypad.core import quat
from bodypad.core.skeleton import JOINTS, SEGMENT_INDEX, SEGMENTS, Skeleton

Array = NDArray[np.float64]

#: bodypad world (x forward, y left, z up) -> BVH axes (y up, facing +z): v_bvh = BVH_FROM_WORLD @ v.
BVH_FROM_WORLD = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
#: Segment whose orientation the BVH root carries (rigid with the pelvis).
ROOT_SEGMENT = "left_pelvis"
ROOT_NAME = "pelvis"
EULER_ORDER = "ZXY"
UNITS_M = {"m": 1.0, "cm": 0.01, "mm": 0.001}
def bvh_nodes() -> list[tuple[str, int, int, int | None]]:
    """The BVH joints in file order: (name, parent node index (-1 root), segment index or -1 for the root,
    index of the segment whose rest vector is the OFFSET, or None for offset zero)."""
    nodes: list[tuple[str, int, int, int | None]] = [(ROOT_NAME, -1, -1, None)]
    # depth-first so children directly follow their parent in the file (required by nesting)
    children: dict[str, list[int]] = {}
    for i, s in enumerate(SEGMENTS):
        children.setdefault(s.parent, []).append(i)

    def visit(joint: str, parent_node: int, offset_seg: int | None) -> None:
        for i in children.get(joint, []):
            nodes.append((SEGMENTS[i].name, parent_node, i, offset_seg))
            visit(SEGMENTS[i].child, len(nodes) - 1, i)

    visit(ROOT_NAME, 0, None)
    return nodes


def _is_leaf(joint: str) -> bool:
    return all(s.parent != joint for s in SEGMENTS)


def fitted_skeleton(track: PoseTrack, height_m: float = 1.75) -> Skeleton:
    """A skeleton whose segment lengths are the track's median joint distances (metres).

    Lengths the joints do not determine (ankle height) follow `height_m`. The clavicle's rise is
    what remains of its length after half the shoulder width.
    """
    j = track.joint_m

    def dist(a: str, b: str) -> float:
        return float(np.median(np.linalg.norm(j[:, JOINTS.index(a)] - j[:, JOINTS.index(b)], axis=-1)))

    width = dist("left_shoulder", "right_shoulder")
    clavicle = (dist("left_shoulder", "chest") + dist("right_shoulder", "chest")) / 2
    rise = float(np.sqrt(max(clavicle ** 2 - (width / 2) ** 2, 1e-6)))
    return Skeleton.from_height(
        height_m, trunk_m=dist("pelvis", "chest"), neck_head_m=dist("chest", "head"), shoulder_rise_m=rise,
        shoulder_width_m=width, hip_spacing_m=dist("left_hip", "right_hip"),
        upper_arm_m=(dist("left_shoulder", "left_elbow") + dist("right_shoulder", "right_elbow")) / 2,
        forearm_m=(dist("left_elbow", "left_wrist") + dist("right_elbow", "right_wrist")) / 2,
        thigh_m=(dist("left_hip", "left_knee") + dist("right_hip", "right_knee")) / 2,
        shin_m=(dist("left_knee", "left_ankle") + dist("right_knee", "right_ankle")) / 2)


def fk_mismatch_m(track: PoseTrack, skeleton: Skeleton) -> float:
    """Largest distance (m) between the track's joints and forward kinematics of its orientations on `skeleton`."""
    fk = skeleton.forward_kinematics(track.pelvis_m, quat.normalize(track.segment_quat))
    return float(np.max(np.linalg.norm(fk - track.joint_m, axis=-1)))


def bvh_text(track: PoseTrack, skeleton: Skeleton, *, units: str = "cm", rate_hz: float | None = None,
             decimals: int = 6) -> str:
    """The BVH file for `track` posed on `skeleton` (see the module docstring).

    Frames are resampled to a uniform `rate_hz` (default: the track's median rate) when the track's
    times are not uniform. `units` is ``"cm"``, ``"m"`` or ``"mm"`` for the file's lengths.
    """
    if units not in UNITS_M:
        raise AnalysisError(f"unknown BVH units {units!r}; use one of {', '.join(UNITS_M)}")
    if len(track) < 2:
        raise AnalysisError("a BVH export needs at least two frames (record longer)")
    track = track.uniform(rate_hz)
    scale = 1.0 / UNITS_M[units]
    m = BVH_FROM_WORLD
    rest = skeleton.rest_vectors_m @ m.T * scale  # (14, 3) in BVH axes and units
    nodes = bvh_nodes()
    n = len(track)
    rot = quat.to_matrix(quat.normalize(track.segment_quat))  # (N, 14, 3, 3) segment -> world
    rot_bvh = m @ rot @ m.T
    glob = np.empty((n, len(nodes), 3, 3))
    columns: list[Array] = []
    fmt = f"{{:.{decimals}f}}"
    lines = ["HIERARCHY"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: angles still exact as a rotation
        for k, (_name, parent, seg, _offset) in enumerate(nodes):
            glob[:, k] = rot_bvh[:, SEGMENT_INDEX[ROOT_SEGMENT] if seg < 0 else seg]
            local = glob[:, k] if parent < 0 else np.swapaxes(glob[:, parent], -1, -2) @ glob[:, k]
            euler = np.unwrap(Rotation.from_matrix(local).as_euler(EULER_ORDER, degrees=True), period=360.0, axis=0)
            if parent < 0:
                columns.append(track.pelvis_m @ m.T * scale)
            columns.append(euler)
    # write the hierarchy text (nodes are depth-first, so a node closes before a later sibling opens)
    open_stack: list[int] = []
    for k, (name, parent, seg, offset_seg) in enumerate(nodes):
        while open_stack and open_stack[-1] != parent:
            open_stack.pop()
            lines.append("  " * len(open_stack) + "}")
        pad = "  " * len(open_stack)
        offset = np.zeros(3) if offset_seg is None else rest[offset_seg]
        lines.append(f"{pad}{'ROOT' if parent < 0 else 'JOINT'} {name}")
        lines.append(pad + "{")
        lines.append(pad + "  OFFSET " + " ".join(fmt.format(v) for v in offset))
        if parent < 0:
            lines.append(pad + "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        else:
            lines.append(pad + "  CHANNELS 3 Zrotation Xrotation Yrotation")
        if seg >= 0 and _is_leaf(SEGMENTS[seg].child):
            lines.append(pad + "  End Site")
            lines.append(pad + "  {")
            lines.append(pad + "    OFFSET " + " ".join(fmt.format(v) for v in rest[seg]))
            lines.append(pad + "  }")
        open_stack.append(k)
    while open_stack:
        open_stack.pop()
        lines.append("  " * len(open_stack) + "}")
    frame_time = (track.t_s[-1] - track.t_s[0]) / (n - 1)
    lines += ["MOTION", f"Frames: {n}", f"Frame Time: {frame_time:.9f}"]
    values = np.concatenate(columns, axis=1)
    buf = io.StringIO()
    np.savetxt(buf, values, fmt=f"%.{decimals}f", delimiter=" ")
    return "\n".join(lines) + "\n" + buf.getvalue()


def write_bvh(track: PoseTrack, path: str | Path, skeleton: Skeleton | None = None, **options: object) -> Path:
    """Write `bvh_text(track, skeleton, **options)` to `path` (default skeleton: 1.75 m body)."""
    p = Path(path)
    text = bvh_text(track, skeleton or Skeleton.from_height(), **options)  # type: ignore[arg-type]
    try:
        p.write_text(text, encoding="ascii")
    except OSError as exc:
        raise AnalysisError(f"cannot write {p}: {exc.strerror} (choose a writable path)") from exc
    return p
