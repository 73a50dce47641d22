"""What a real IMU does to the ideal signal: white noise, offsets, drifting offsets, gain errors,
sample-time jitter, and int16 quantisation at a full-scale range with clipping.

Presets (`PRESETS`) are named after the part whose datasheet they follow, InvenSense
"MPU-6000 and MPU-6050 Product Specification", PS-MPU-6000A-00 rev. 3.4 (2013), §6.1-6.2:

- gyro rate noise spectral density 0.005 deg/s/sqrt(Hz); initial zero-rate output (ZRO) tolerance
  +-20 deg/s; sensitivity tolerance +-3 %
- accelerometer noise power spectral density 400 ug/sqrt(Hz); initial zero-g tolerance +-50 mg (x, y),
  +-80 mg (z); sensitivity tolerance +-3 %
- full-scale ranges +-2/4/8/16 g and +-250/500/1000/2000 deg/s, 16-bit two's complement output

``mpu6050`` (the default) is such a part after the usual at-rest offset calibration at start-up: the
datasheet's noise, small residual offsets (gyro 0.5 deg/s, accel 0.5 mg, standard deviation) and no
gain error. ``mpu6050-raw`` is an uncalibrated part: offsets and gains drawn with the datasheet's
tolerances as two standard deviations. ``none`` leaves only quantisation. In every preset the
offsets also wander as a random walk; the MPU-6050 datasheet gives no in-run bias stability, so the
walk rates (gyro 0.002 deg/s/sqrt(s), accel 0.01 mg/sqrt(s)) are an assumption of the order seen on
consumer MEMS parts. White noise per sample is density x sqrt(rate/2) (the digital low-pass set to
half the output rate). Sample-time jitter models a host MCU triggering reads with interrupt latency:
each sample is taken, and stamped, a normally distributed few microseconds off its nominal time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from bodypad.protocol.scaling import COUNTS_FULL_SCALE, STANDARD_GRAVITY_M_S2

Array = NDArray[np.float64]

ACC_RANGES_G = (2, 4, 8, 16)
GYR_RANGES_DPS = (250, 500, 1000, 2000)
#: AK8963 / AK09916 magnetometers (MPU-9250, ICM-20948): +-4912 uT over 16 bits, 0.15 uT per count.
MAG_RANGE_UT = 4912


@dataclass(frozen=True)
class ImuErrorModel:
    """Error parameters of one IMU model (standard deviations unless said otherwise)."""

    name: str
    gyr_noise_dps_sqrt_hz: float
    acc_noise_ug_sqrt_hz: float
    gyr_bias_dps: float
    acc_bias_mg: tuple[float, float, float]
    gyr_bias_walk_dps_sqrt_s: float
    acc_bias_walk_mg_sqrt_s: float
    gyr_gain_error: float
    acc_gain_error: float
    mag_noise_uT: float
    jitter_us: float


PRESETS: dict[str, ImuErrorModel] = {
    "mpu6050": ImuErrorModel("mpu6050", 0.005, 400.0, 0.5, (0.5, 0.5, 0.5), 0.002, 0.01, 0.0, 0.0, 0.3, 20.0),
    "mpu6050-raw": ImuErrorModel("mpu6050-raw", 0.005, 400.0, 10.0, (25.0, 25.0, 40.0), 0.002, 0.01,
                                 0.015, 0.015, 0.3, 20.0),
    "none": ImuErrorModel("none", 0.0, 0.0, 0.0, (0.0, 0.0, 0.0), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
}


def preset(name: str, jitter_us: float | None = None) -> ImuErrorModel:
    """A preset by name, optionally with another jitter (microseconds)."""
    model = PRESETS[name]
    return model if jitter_us is None else replace(model, jitter_us=jitter_us)


def quantise(values: Array, full_scale: float) -> NDArray[np.int16]:
    """int16 counts for physical values at +-`full_scale` (same unit): round, then clip to [-32768, 32767]."""
    counts = np.rint(np.asarray(values, dtype=np.float64) * (COUNTS_FULL_SCALE / full_scale))
    return np.clip(counts, -32768, 32767).astype(np.int16)


class SensorErrors:
    """Per-sensor error state for S sensors: constant offsets and gains drawn once, offset walks carried on."""

    def __init__(self, model: ImuErrorModel, n_sensors: int, rate_hz: float, seed: int) -> None:
        rng = np.random.default_rng([seed, 0xB1A5])
        self.model = model
        self.rate_hz = rate_hz
        g = STANDARD_GRAVITY_M_S2
        self.gyr_offset = np.radians(model.gyr_bias_dps) * rng.standard_normal((n_sensors, 3))
        self.acc_offset = np.asarray(model.acc_bias_mg) * 1e-3 * g * rng.standard_normal((n_sensors, 3))
        self.gyr_gain = 1.0 + model.gyr_gain_error * rng.standard_normal((n_sensors, 3))
        self.acc_gain = 1.0 + model.acc_gain_error * rng.standard_normal((n_sensors, 3))
        bandwidth = rate_hz / 2
        self.gyr_sd = math.radians(model.gyr_noise_dps_sqrt_hz) * math.sqrt(bandwidth)
        self.acc_sd = model.acc_noise_ug_sqrt_hz * 1e-6 * g * math.sqrt(bandwidth)
        dt = 1.0 / rate_hz
        self.gyr_walk_sd = math.radians(model.gyr_bias_walk_dps_sqrt_s) * math.sqrt(dt)
        self.acc_walk_sd = model.acc_bias_walk_mg_sqrt_s * 1e-3 * g * math.sqrt(dt)
        self.gyr_walk = np.zeros((n_sensors, 3))
        self.acc_walk = np.zeros((n_sensors, 3))

    def apply(self, acc: Array, gyr: Array, mag: Array, rng: np.random.Generator) -> tuple[Array, Array, Array]:
        """Corrupt one block of ideal signals (N, S, 3) in time order; advances the offset walks."""
        n = acc.shape[0]
        gyr_walk = self.gyr_walk + np.cumsum(self.gyr_walk_sd * rng.standard_normal(gyr.shape), axis=0)
        acc_walk = self.acc_walk + np.cumsum(self.acc_walk_sd * rng.standard_normal(acc.shape), axis=0)
        if n:
            self.gyr_walk, self.acc_walk = gyr_walk[-1].copy(), acc_walk[-1].copy()
        gyr_out = self.gyr_gain * gyr + self.gyr_offset + gyr_walk + self.gyr_sd * rng.standard_normal(gyr.shape)
        acc_out = self.acc_gain * acc + self.acc_offset + acc_walk + self.acc_sd * rng.standard_normal(acc.shape)
        mag_out = mag + self.model.mag_noise_uT * rng.standard_normal(mag.shape)
        return acc_out, gyr_out, mag_out

    def jitter_s(self, shape: tuple[int, ...], rng: np.random.Generator) -> Array:
        """Sample-time offsets (seconds), clipped to a quarter period."""
        limit = 0.25 / self.rate_hz
        return np.clip(self.model.jitter_us * 1e-6 * rng.standard_normal(shape), -limit, limit)
