"""Where the simulated sensors sit on the body: segment, spot on the segment, and mounting rotation.

The paper's ten-sensor placement (§III-A, Fig. 3): chest, head, both upper arms, forearms, thighs
and shins. Each sensor is strapped to the surface of its segment: its position is given in the
segment frame (body frame at the N-pose) as a fraction of the way along the segment from its
parent joint plus an offset out to the skin, in fractions of body height so that it scales with
the body. The lever arm from the joint matters to the accelerometer (centripetal and tangential
acceleration).

The mounting rotation (sensor frame -> segment frame) is how the board happens to be strapped on;
users strap boards any way round, so it is random by default (seeded) and calibration has to find it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from bodypad.core.skeleton import SEGMENT_INDEX, Skeleton
from bodypad.sim.motion import xyzw_to_wxyz

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Placement:
    """A sensor spot: `segment` name, `along` (0 = parent joint, 1 = child joint) and `offset_h`
    (3,) in the segment frame, fractions of body height."""

    name: str
    segment: str
    along: float
    offset_h: tuple[float, float, float]

    def position_m(self, skeleton: Skeleton) -> Array:
        """(3,) sensor position in the segment frame relative to the segment's parent joint, metres."""
        rest = skeleton.rest_vectors_m[SEGMENT_INDEX[self.segment]]
        return self.along * rest + np.asarray(self.offset_h) * skeleton.height_m


#: The paper's placement, in sensor-id order (id 0 = chest).
PAPER_PLACEMENT: tuple[Placement, ...] = (
    Placement("chest", "chest", 0.95, (0.055, 0.0, 0.0)),            # on the sternum
    Placement("head", "head", 1.0, (0.0, 0.0, 0.055)),               # on top of the head (headband / cap)
    Placement("left_upper_arm", "left_upper_arm", 0.5, (0.0, 0.025, 0.0)),   # outside of the mid upper arm
    Placement("right_upper_arm", "right_upper_arm", 0.5, (0.0, -0.025, 0.0)),
    Placement("left_forearm", "left_forearm", 0.8, (0.0, 0.02, 0.0)),        # back of the wrist
    Placement("right_forearm", "right_forearm", 0.8, (0.0, -0.02, 0.0)),
    Placement("left_thigh", "left_thigh", 0.5, (0.04, 0.015, 0.0)),          # front-outside of the mid thigh
    Placement("right_thigh", "right_thigh", 0.5, (0.04, -0.015, 0.0)),
    Placement("left_shin", "left_shin", 0.45, (0.025, 0.0, 0.0)),            # on the shin bone
    Placement("right_shin", "right_shin", 0.45, (0.025, 0.0, 0.0)),
)

DEFAULT_PLACEMENT: tuple[str, ...] = tuple(p.name for p in PAPER_PLACEMENT)

#: Sensors on sites that are not segments of the model (`bodypad.files.body_config.EXTRA_SITES`). The model has
#: no ankle joint, so a foot sensor rides rigidly on its shin at the ankle, on the instep (forward of and
#: below the ankle joint); the lower-back sensor sits on the sacrum, behind the pelvis joint.
FOOT_PLACEMENT: tuple[Placement, ...] = (
    Placement("left_foot", "left_shin", 1.0, (0.04, 0.0, -0.01)),
    Placement("right_foot", "right_shin", 1.0, (0.04, 0.0, -0.01)),
)
LOWER_BACK_PLACEMENT = Placement("pelvis", "left_pelvis", 0.0, (-0.06, 0.0, 0.02))


def mounting(kind: str, n: int, seed: int) -> Array:
    """(n, 4) sensor-to-segment rotations, scalar-first: ``random`` (seeded, uniform) or ``aligned`` (identity)."""
    if kind == "aligned":
        return np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    if kind == "random":
        return xyzw_to_wxyz(Rotation.random(n, random_state=np.random.default_rng([seed, 0x30])).as_quat())
    raise ValueError(f"mounting must be 'random' or 'aligned', got {kind!r}")
