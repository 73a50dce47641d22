"""A miscalibrated setup for the correction tests: the true body, a wrong one, boards mounted off."""

from __future__ import annotations

import numpy as np

from bodypad.core import quat
from bodypad.core.skeleton import SEGMENT_INDEX, Skeleton

TRUE_BODY = Skeleton.from_height(1.75)
#: The setup's systematic errors: upper arms 8 % too long, shins 5 % too short, three boards 8° off.
WRONG_BODY = Skeleton.from_height(1.75, upper_arm_m=TRUE_BODY.lengths_m["upper_arm_m"] * 1.08,
                                  shin_m=TRUE_BODY.lengths_m["shin_m"] * 0.95)
MOUNT_ERROR = quat.from_axis_angle([0.3, 1.0, 0.2], np.radians(8.0))


def biased(truth) -> np.ndarray:
    """The joints the setup reports for `truth`: three boards turned by MOUNT_ERROR, on WRONG_BODY."""
    q = truth.segment_quat.copy()
    for s in ("left_forearm", "right_forearm", "left_thigh"):
        q[:, SEGMENT_INDEX[s]] = quat.multiply(q[:, SEGMENT_INDEX[s]], MOUNT_ERROR)
    return WRONG_BODY.forward_kinematics(truth.pelvis_m, q)
