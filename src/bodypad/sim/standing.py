"""A person standing still with slight postural sway, seen by body-worn IMUs.

The minimal built-in body for `sim://still`: every sensor sways with its segment about the
ankles (anterior-posterior and medio-lateral, ~0.2-0.4 Hz, < 1 deg, typical of quiet stance:
Winter, "Human balance and posture control during standing and walking", Gait & Posture 3(4),
1995, doi:10.1016/0966-6362(96)82849-9). Signals are physically consistent: the accelerometer
reads the specific force (gravity reaction, z-up world) in the sensor frame and the gyroscope the
sway's angular velocity in the sensor frame, plus white noise and a constant per-sensor bias at the
MPU-6050 datasheet's typical values (InvenSense PS-MPU-6000A rev 3.4: gyro noise 0.005 deg/s/sqrt(Hz),
accel noise 400 ug/sqrt(Hz), gyro zero-rate offset up to +-20 deg/s, here drawn at a few deg/s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from bodypad.protocol.scaling import STANDARD_GRAVITY_M_S2

#: The paper's ten-sensor placement (§III-A): chest, head, upper arms, forearms, thighs, shins.
DEFAULT_PLACEMENT = (
    "chest", "head", "left_upper_arm", "right_upper_arm", "left_forearm", "right_forearm",
    "left_thigh", "right_thigh", "left_shin", "right_shin",
)

GYR_NOISE_DEG_S_SQRT_HZ = 0.005
ACC_NOISE_G_SQRT_HZ = 400e-6


@dataclass(frozen=True)
class StandingParams:
    rate_hz: float = 200.0
    sway_amplitude_deg: float = 0.6
    gyr_bias_sd_deg_s: float = 2.0
    seed: int = 0


class StandingBody:
    """Generates (acc_m_s2, gyr_rad_s, mag_uT) blocks for each sensor of a standing person."""

    def __init__(self, n_sensors: int, params: StandingParams) -> None:
        rng = np.random.default_rng(params.seed)
        self.params = params
        self.n_sensors = n_sensors
        self._rng = rng
        # How each board sits on its segment: any orientation (users strap boards any way round).
        self._mount = Rotation.random(n_sensors, random_state=params.seed)
        self._gyr_bias_rad_s = np.radians(rng.normal(0.0, params.gyr_bias_sd_deg_s, (n_sensors, 3)))
        self._freq_hz = rng.uniform(0.2, 0.4, (n_sensors, 2))
        self._phase = rng.uniform(0, 2 * np.pi, (n_sensors, 2))
        bandwidth_hz = params.rate_hz / 2
        self._gyr_sd = np.radians(GYR_NOISE_DEG_S_SQRT_HZ) * np.sqrt(bandwidth_hz)
        self._acc_sd = ACC_NOISE_G_SQRT_HZ * STANDARD_GRAVITY_M_S2 * np.sqrt(bandwidth_hz)
        # Earth field, mid-latitude: 20 uT north (+x), 45 uT down.
        self._mag_world_uT = np.array([20.0, 0.0, -45.0])

    def sensor_to_world(self, t_s: np.ndarray, sensor: int) -> Rotation:
        """True orientation of one sensor at times `t_s` (N,), noise-free: sway after mounting."""
        amp = np.radians(self.params.sway_amplitude_deg)
        phase = 2 * np.pi * self._freq_hz[sensor][None, :] * t_s[:, None] + self._phase[sensor][None, :]
        sway = Rotation.from_rotvec(np.column_stack([amp * np.sin(phase), np.zeros(len(t_s))]))
        return sway * self._mount[sensor]

    def block(self, t_s: np.ndarray, sensor: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signals at times `t_s` (N,) for one sensor: acc (N,3) m/s^2, gyr (N,3) rad/s, mag (N,3) uT."""
        amp = np.radians(self.params.sway_amplitude_deg)
        w = 2 * np.pi * self._freq_hz[sensor]
        phase = w[None, :] * t_s[:, None] + self._phase[sensor][None, :]
        rates = amp * w[None, :] * np.cos(phase)  # (N, 2): sway rates about world x and y
        world_to_sensor = self.sensor_to_world(t_s, sensor).inv()
        gravity_reaction = np.array([0.0, 0.0, STANDARD_GRAVITY_M_S2])
        acc = world_to_sensor.apply(gravity_reaction)
        gyr = world_to_sensor.apply(np.column_stack([rates, np.zeros(len(t_s))]))
        mag = world_to_sensor.apply(self._mag_world_uT)
        n = len(t_s)
        acc = acc + self._rng.normal(0.0, self._acc_sd, (n, 3))
        gyr = gyr + self._gyr_bias_rad_s[sensor] + self._rng.normal(0.0, self._gyr_sd, (n, 3))
        mag = mag + self._rng.normal(0.0, 0.3, (n, 3))
        return acc, gyr, mag
