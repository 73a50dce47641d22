"""The body model: 15 joints linked by 14 rigid segments, rest vectors, lengths from body height, FK.

The paper's skeleton (§II-B, Fig. 3: "14 segments and 15 joints", the centre of the body as root)
with the joints its experiments record (§IV: chest, head, shoulders, elbows, wrists, hips, knees,
ankles) plus the pelvis as root::

    pelvis ─ chest ─ head
      │        ├─ left_shoulder ─ left_elbow ─ left_wrist      (and right_…)
      │        └─ right_shoulder …
      ├─ left_hip ─ left_knee ─ left_ankle                     (and right_…)
      └─ right_hip …

Each segment runs from a parent joint to a child joint and carries a rest vector ``V_S`` (metres, body
frame: x forward, y left, z up) describing the N-pose: standing upright, facing +x, arms hanging by
the sides, legs straight. A segment orientation ``Q_S`` (scalar-first ``(w, x, y, z)``, segment to
world) is the identity in the N-pose. Forward kinematics is the paper's eq. (6)-(8)::

    P_child = P_parent + Q_S ⊗ V_S ⊗ Q_S⁻¹

The clavicle segments are rigid with the trunk and the pelvis segments with the pelvis; they are
segments of their own so that every non-root joint has exactly one parent segment.

Segment lengths default to fractions of body height H from Winter, "Biomechanics and Motor Control
of Human Movement", 4th ed., Wiley 2009, Fig. 4.1 (after Drillis & Contini 1966, "Body segment
parameters", Rep. 1166-03, New York University): joint heights above the floor ankle 0.039H,
knee 0.285H, hip 0.530H, chest (nipple line) 0.720H, shoulder 0.818H, chin 0.870H; upper arm 0.186H,
forearm 0.146H, shoulder width 0.259H. The head joint is taken at the head's centre, halfway from
chin (0.870H) to vertex (1.0H). Winter's hip width (0.191H) spans the greater trochanters; the hip
joint centres sit closer, here 0.100H apart (an approximation: give ``hip_spacing_m`` to override).
Every length can be overridden in metres.

Pure numpy, no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core.quat import rotate

Array = NDArray[np.float64]

JOINTS: tuple[str, ...] = (
    "pelvis", "chest", "head",
    "left_shoulder", "left_elbow", "left_wrist",
    "right_shoulder", "right_elbow", "right_wrist",
    "left_hip", "left_knee", "left_ankle",
    "right_hip", "right_knee", "right_ankle",
)


class Segment(NamedTuple):
    """One rigid segment: its name and the joints it links (parent is nearer the pelvis)."""

    name: str
    parent: str
    child: str


#: In topological order: every segment's parent joint is the pelvis or a child of an earlier segment.
SEGMENTS: tuple[Segment, ...] = (
    Segment("chest", "pelvis", "chest"),
    Segment("head", "chest", "head"),
    Segment("left_clavicle", "chest", "left_shoulder"),
    Segment("left_upper_arm", "left_shoulder", "left_elbow"),
    Segment("left_forearm", "left_elbow", "left_wrist"),
    Segment("right_clavicle", "chest", "right_shoulder"),
    Segment("right_upper_arm", "right_shoulder", "right_elbow"),
    Segment("right_forearm", "right_elbow", "right_wrist"),
    Segment("left_pelvis", "pelvis", "left_hip"),
    Segment("left_thigh", "left_hip", "left_knee"),
    Segment("left_shin", "left_knee", "left_ankle"),
    Segment("right_pelvis", "pelvis", "right_hip"),
    Segment("right_thigh", "right_hip", "right_knee"),
    Segment("right_shin", "right_knee", "right_ankle"),
)

SEGMENT_NAMES: tuple[str, ...] = tuple(s.name for s in SEGMENTS)
JOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(JOINTS)}
SEGMENT_INDEX: dict[str, int] = {name: i for i, name in enumerate(SEGMENT_NAMES)}
#: (14,) joint index of each segment's parent and child joint.
SEGMENT_PARENT_JOINT = np.array([JOINT_INDEX[s.parent] for s in SEGMENTS])
SEGMENT_CHILD_JOINT = np.array([JOINT_INDEX[s.child] for s in SEGMENTS])
ROOT_JOINT = "pelvis"

# Winter (2009) Fig. 4.1 fractions of body height (see the module docstring).
ANKLE_HEIGHT = 0.039
KNEE_HEIGHT = 0.285
HIP_HEIGHT = 0.530
CHEST_HEIGHT = 0.720
SHOULDER_HEIGHT = 0.818
CHIN_HEIGHT = 0.870
UPPER_ARM = 0.186
FOREARM = 0.146
SHOULDER_WIDTH = 0.259
HIP_JOINT_SPACING = 0.100  # approximation, see the module docstring


@dataclass(frozen=True)
class BodyDimensions:
    """Body height and the lengths (metres) the skeleton is built from.

    `from_height` fills every length from the anthropometric ratios; any length given explicitly
    (not None) wins. Lengths are in metres, all positive.
    """

    height_m: float = 1.75
    trunk_m: float | None = None          # pelvis -> chest joint (vertical)
    neck_head_m: float | None = None      # chest joint -> head centre (vertical)
    shoulder_rise_m: float | None = None  # chest joint -> shoulder joint, vertical part
    shoulder_width_m: float | None = None  # between the shoulder joints
    upper_arm_m: float | None = None
    forearm_m: float | None = None
    hip_spacing_m: float | None = None    # between the hip joint centres
    thigh_m: float | None = None
    shin_m: float | None = None
    ankle_height_m: float | None = None   # ankle joint above the floor when standing

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"{f.name} must be a positive number of metres, got {value!r}")

    def resolved(self) -> dict[str, float]:
        """Every length in metres, defaults filled from the height ratios."""
        h = self.height_m
        defaults = {
            "trunk_m": (CHEST_HEIGHT - HIP_HEIGHT) * h,
            "neck_head_m": ((CHIN_HEIGHT + 1.0) / 2 - CHEST_HEIGHT) * h,
            "shoulder_rise_m": (SHOULDER_HEIGHT - CHEST_HEIGHT) * h,
            "shoulder_width_m": SHOULDER_WIDTH * h,
            "upper_arm_m": UPPER_ARM * h,
            "forearm_m": FOREARM * h,
            "hip_spacing_m": HIP_JOINT_SPACING * h,
            "thigh_m": (HIP_HEIGHT - KNEE_HEIGHT) * h,
            "shin_m": (KNEE_HEIGHT - ANKLE_HEIGHT) * h,
            "ankle_height_m": ANKLE_HEIGHT * h,
        }
        return {k: (getattr(self, k) if getattr(self, k) is not None else v) for k, v in defaults.items()}


@dataclass(frozen=True)
class Skeleton:
    """Rest vectors of the 14 segments for one body, and forward kinematics.

    `rest_vectors_m` is (14, 3), metres, body frame, in `SEGMENTS` order.
    """

    dimensions: BodyDimensions = field(default_factory=BodyDimensions)
    rest_vectors_m: Array = field(init=False, repr=False, compare=False)
    lengths_m: dict[str, float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        d = self.dimensions.resolved()
        half_shoulder = d["shoulder_width_m"] / 2
        half_hip = d["hip_spacing_m"] / 2
        vectors = {
            "chest": (0.0, 0.0, d["trunk_m"]),
            "head": (0.0, 0.0, d["neck_head_m"]),
            "left_clavicle": (0.0, half_shoulder, d["shoulder_rise_m"]),
            "left_upper_arm": (0.0, 0.0, -d["upper_arm_m"]),
            "left_forearm": (0.0, 0.0, -d["forearm_m"]),
            "right_clavicle": (0.0, -half_shoulder, d["shoulder_rise_m"]),
            "right_upper_arm": (0.0, 0.0, -d["upper_arm_m"]),
            "right_forearm": (0.0, 0.0, -d["forearm_m"]),
            "left_pelvis": (0.0, half_hip, 0.0),
            "left_thigh": (0.0, 0.0, -d["thigh_m"]),
            "left_shin": (0.0, 0.0, -d["shin_m"]),
            "right_pelvis": (0.0, -half_hip, 0.0),
            "right_thigh": (0.0, 0.0, -d["thigh_m"]),
            "right_shin": (0.0, 0.0, -d["shin_m"]),
        }
        rest = np.array([vectors[name] for name in SEGMENT_NAMES], dtype=np.float64)
        object.__setattr__(self, "rest_vectors_m", rest)
        object.__setattr__(self, "lengths_m", d)

    @classmethod
    def from_height(cls, height_m: float = 1.75, **overrides: float) -> Skeleton:
        """A skeleton sized from body height (metres); keyword overrides are `BodyDimensions` fields."""
        return cls(BodyDimensions(height_m=height_m, **overrides))

    @property
    def height_m(self) -> float:
        return self.dimensions.height_m

    @property
    def pelvis_height_m(self) -> float:
        """Height of the pelvis joint above the floor in the N-pose, metres."""
        d = self.lengths_m
        return d["ankle_height_m"] + d["thigh_m"] + d["shin_m"]

    def segment_length_m(self, name: str) -> float:
        return float(np.linalg.norm(self.rest_vectors_m[SEGMENT_INDEX[name]]))

    def rest_joint_positions_m(self, pelvis_m: ArrayLike = (0.0, 0.0, 0.0)) -> Array:
        """(15, 3) joint positions of the N-pose with the pelvis at `pelvis_m`, metres."""
        return self.forward_kinematics(np.asarray(pelvis_m, dtype=np.float64),
                                       np.tile([1.0, 0.0, 0.0, 0.0], (len(SEGMENTS), 1)))

    def forward_kinematics(self, pelvis_m: ArrayLike, segment_quat: ArrayLike) -> Array:
        """Joint positions from the root position and the segment orientations (eq. 6-8).

        `pelvis_m` (..., 3) metres, world; `segment_quat` (..., 14, 4) scalar-first, segment to world,
        unit norm. Returns (..., 15, 3) metres, in `JOINTS` order.
        """
        return forward_kinematics(pelvis_m, segment_quat, self.rest_vectors_m)


def cross(a: Array, b: Array) -> Array:
    """Cross product over the last axis (3), broadcasting; `np.cross` without its axis juggling."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(np.shape(a), np.shape(b)))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def forward_kinematics(pelvis_m: ArrayLike, segment_quat: ArrayLike, rest_vectors_m: ArrayLike) -> Array:
    """Paper eq. (6)-(8) over the whole tree, batched over any leading axes.

    `pelvis_m` (..., 3); `segment_quat` (..., 14, 4) scalar-first; `rest_vectors_m` (14, 3) body frame.
    Returns (..., 15, 3) joint positions in the units of `pelvis_m` and `rest_vectors_m`.
    """
    pelvis = np.asarray(pelvis_m, dtype=np.float64)
    quats = np.asarray(segment_quat, dtype=np.float64)
    rest = np.asarray(rest_vectors_m, dtype=np.float64)
    if quats.shape[-2:] != (len(SEGMENTS), 4) or rest.shape != (len(SEGMENTS), 3):
        raise ValueError(f"segment_quat must be (..., {len(SEGMENTS)}, 4) and rest vectors ({len(SEGMENTS)}, 3), "
                         f"got {quats.shape} and {rest.shape}")
    lead = np.broadcast_shapes(pelvis.shape[:-1], quats.shape[:-2])
    offsets = rotate(quats, rest)  # (..., 14, 3): every segment vector in the world at once
    joints = np.empty(lead + (len(JOINTS), 3))
    joints[..., JOINT_INDEX[ROOT_JOINT], :] = pelvis
    for s, (parent, child) in enumerate(zip(SEGMENT_PARENT_JOINT, SEGMENT_CHILD_JOINT, strict=True)):
        joints[..., child, :] = joints[..., parent, :] + offsets[..., s, :]
    return joints
