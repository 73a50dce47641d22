"""Ideal (noise-free) IMU signals of sensors riding on body segments.

For a sensor on segment S at position r (segment frame, from the segment's parent joint J) with
mounting rotation M (sensor -> segment), the segment's orientation R (segment -> world), angular
velocity w and angular acceleration a (world frame):

- position      p = P_J + R r
- acceleration  p'' = P_J'' + a x (R r) + w x (w x (R r))      (rigid body, lever arm R r)
- accelerometer f = (R M)^T (p'' - g),  g = (0, 0, -9.80665) m/s^2: the specific force, so a sensor at
  rest reads +9.81 m/s^2 along the world's up axis, one in free fall reads zero
- gyroscope     w_s = (R M)^T w: angular velocity in the sensor frame
- magnetometer  m_s = (R M)^T B, B the local geomagnetic field

(e.g. Titterton & Weston, "Strapdown Inertial Navigation Technology", 2nd ed., IET 2004, ch. 3;
the earth's rotation, 7.3e-5 rad/s, is far below consumer-gyro noise and left out.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bodypad.core.quat import conjugate, multiply, rotate
from bodypad.core.skeleton import SEGMENT_INDEX, SEGMENT_PARENT_JOINT, cross
from bodypad.protocol.scaling import STANDARD_GRAVITY_M_S2
from bodypad.sim.motion import Kinematics

Array = NDArray[np.float64]

GRAVITY_WORLD_M_S2 = np.array([0.0, 0.0, -STANDARD_GRAVITY_M_S2])
#: Geomagnetic field in the world frame, uT: 20 uT towards +x (north, the way the user faces), 45 uT
#: down; a mid-latitude field (central Europe: ~20 uT horizontal, ~44 uT vertical, NOAA WMM2020).
FIELD_WORLD_UT = np.array([20.0, 0.0, -45.0])


@dataclass(frozen=True)
class ImuSignals:
    """Ideal signals at N times for S sensors: acc_m_s2, gyr_rad_s, mag_uT (N, S, 3) in each sensor's frame;
    sensor_quat (N, S, 4) sensor -> world and sensor_m (N, S, 3) world positions."""

    acc_m_s2: Array
    gyr_rad_s: Array
    mag_uT: Array
    sensor_quat: Array
    sensor_m: Array


def sensor_signals(kin: Kinematics, segments: list[str], positions_m: Array, mount_quat: Array) -> ImuSignals:
    """Ideal IMU signals for sensors on `segments` at `positions_m` (S, 3) with mountings (S, 4)."""
    seg = np.array([SEGMENT_INDEX[name] for name in segments])
    joint = SEGMENT_PARENT_JOINT[seg]
    q_seg = kin.segment_quat[:, seg]                 # (N, S, 4)
    omega = kin.omega_rad_s[:, seg]
    alpha = kin.alpha_rad_s2[:, seg]
    lever = rotate(q_seg, positions_m[None])         # (N, S, 3) world
    position = kin.joint_m[:, joint] + lever
    accel = (kin.joint_acc_m_s2[:, joint] + cross(alpha, lever)
             + cross(omega, cross(omega, lever)))
    q_sensor = multiply(q_seg, mount_quat[None])
    to_sensor = conjugate(q_sensor)
    return ImuSignals(
        acc_m_s2=rotate(to_sensor, accel - GRAVITY_WORLD_M_S2),
        gyr_rad_s=rotate(to_sensor, omega),
        mag_uT=rotate(to_sensor, np.broadcast_to(FIELD_WORLD_UT, omega.shape)),
        sensor_quat=q_sensor,
        sensor_m=position,
    )
