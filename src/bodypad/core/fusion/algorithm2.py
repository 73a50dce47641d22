"""The paper's Algorithm 2, "Merge the Gyro and Accel data", as a selectable filter ("paper-alg2").

Kasthuri Arachchi et al. 2016 (see `gravity_ekf`), §III-E, eq. (14)/(15) and Algorithm 2. Per sample:

1. the accelerometer goes through a median filter (causal, the last ``median_window`` samples per axis);
2. the gyroscope goes through a high-pass filter (first order, cut-off ``gyr_highpass_hz``; it removes the
   constant bias): ``y_k = α (y_{k−1} + x_k − x_{k−1})``, ``α = τ / (τ + T)``, ``τ = 1 / (2π f_c)``,
   starting from rest (``x_{−1} = y_{−1} = 0``), so a rotation under way at the first sample passes;
3. the gravity EKF of eq. (2)–(5), (11)–(13) runs with the filtered gyroscope as control input and the
   filtered accelerometer as measurement ("g = Ext. Kal. Filter(gyro, accel)");
4. the tilt angles come from that gravity vector ``g`` by eq. (14) ``asin(x / gravity)`` or eq. (15)
   ``atan(x / z)``, merged by the threshold: eq. (14) when ``|x| / |g|`` exceeds ``merge_threshold_g``
   (there ``z`` is small and eq. (15) degrades), else eq. (15). The same for ``y``. Pitch
   ``θ = −angle(x)``, roll ``φ = angle(y)`` (ZYX Euler angles, the paper's angle representation);
5. the heading is the gyroscope integrated over time ("Angle_g = ∫ g dt") through the ZYX Euler rate
   equation ``ψ̇ = (ω_y sin φ + ω_z cos φ) / cos θ``.

The orientation is ``q = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ)``. On the threshold: the paper prints
"0.4477539 m/s²"; the value is 917/2048, a raw-count fraction, and only makes sense as a fraction of
gravity (a tilt of about 26.6°), so it is applied to ``|x| / |g|`` here. Like the paper's method this is
valid for tilts below 90° (``atan`` loses the quadrant when the sensor is upside down, and the Euler
angles are singular at ``θ = ±90°``); it is here to be measured, not as a default.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core.fusion.base import OrientationFilter, Vec3, require
from bodypad.core.fusion.gravity_ekf import GravityEkf, GravityEkfParams


@dataclass(frozen=True)
class Algorithm2Params:
    """Settings of Algorithm 2; the EKF noise settings are those of `GravityEkfParams`."""

    #: Median filter length on the accelerometer, samples (odd).
    median_window: int = 5
    #: High-pass cut-off on the gyroscope, Hz.
    gyr_highpass_hz: float = 0.01
    #: Threshold merging eq. (14) and (15), as a fraction of gravity (printed as 0.4477539).
    merge_threshold_g: float = 0.4477539
    gyr_noise_rad_s: float = GravityEkfParams.gyr_noise_rad_s
    gravity_walk_m_s2: float = GravityEkfParams.gravity_walk_m_s2
    acc_noise_m_s2: float = GravityEkfParams.acc_noise_m_s2
    initial_sigma_m_s2: float = GravityEkfParams.initial_sigma_m_s2

    def __post_init__(self) -> None:
        require(
            isinstance(self.median_window, int) and self.median_window >= 1 and self.median_window % 2 == 1,
            f"median_window must be an odd number of samples >= 1, got {self.median_window!r}",
        )
        require(math.isfinite(self.gyr_highpass_hz) and self.gyr_highpass_hz > 0,
                f"gyr_highpass_hz must be > 0, got {self.gyr_highpass_hz!r}")
        require(0.0 < self.merge_threshold_g < 1.0,
                f"merge_threshold_g must be between 0 and 1, got {self.merge_threshold_g!r}")
        self.ekf_params()  # validates the EKF fields

    def ekf_params(self) -> GravityEkfParams:
        return GravityEkfParams(
            gyr_noise_rad_s=self.gyr_noise_rad_s,
            gravity_walk_m_s2=self.gravity_walk_m_s2,
            acc_noise_m_s2=self.acc_noise_m_s2,
            initial_sigma_m_s2=self.initial_sigma_m_s2,
        )


def merged_angle(c: float, z: float, norm: float, threshold: float) -> float:
    """Tilt angle (rad) of one axis from gravity components: eq. (14) ``asin(c/|g|)`` above the
    threshold (``|c|/|g| > threshold``), else eq. (15) ``atan(c/z)``."""
    if norm <= 0.0:
        return 0.0
    r = c / norm
    if abs(r) > threshold or z == 0.0:
        return math.asin(max(-1.0, min(1.0, r)))
    return math.atan(c / z)


def euler_zyx_quat(yaw: float, pitch: float, roll: float) -> tuple[float, float, float, float]:
    """``q_z(yaw) ⊗ q_y(pitch) ⊗ q_x(roll)`` as (w, x, y, z); angles in rad."""
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


class Algorithm2Filter(OrientationFilter):
    """"paper-alg2": median-filtered accel, high-passed gyro, the gravity EKF, merged asin/atan tilt,
    integrated heading (Algorithm 2, eq. 14/15)."""

    name = "paper-alg2"
    Params = Algorithm2Params
    summary = "the paper's Algorithm 2: median accel, high-pass gyro, EKF, asin/atan tilt, integrated heading"

    params: Algorithm2Params

    def _derive(self, params: Algorithm2Params) -> Mapping[str, float]:
        self._ekf = GravityEkf(params.ekf_params())
        tau = 1.0 / (2.0 * math.pi * params.gyr_highpass_hz)
        return {"highpass_tau_s": tau, "dt_s": self.dt_s}

    def reset(self) -> None:
        self._ekf.reset()
        n = self.params.median_window
        self._win: list[list[float]] = [[0.0] * n, [0.0] * n, [0.0] * n]
        self._win_i = 0
        self._hp_x = [0.0, 0.0, 0.0]
        self._hp_y = [0.0, 0.0, 0.0]
        self._started = False
        self._yaw = 0.0
        self._pitch = 0.0
        self._roll = 0.0
        self._bias = (0.0, 0.0, 0.0)

    def _median(self, ax: float, ay: float, az: float) -> tuple[float, float, float]:
        win = self._win
        i = self._win_i
        win[0][i] = ax
        win[1][i] = ay
        win[2][i] = az
        n = len(win[0])
        self._win_i = (i + 1) % n
        m = n // 2
        return sorted(win[0])[m], sorted(win[1])[m], sorted(win[2])[m]

    def update(
        self,
        acc_m_s2: Vec3 | None,
        gyr_rad_s: Vec3,
        mag_uT: Vec3 | None = None,
        dt_s: float | None = None,
    ) -> None:
        t = self.dt_s if dt_s is None else dt_s
        bx, by, bz = self._bias
        wx, wy, wz = gyr_rad_s
        wx -= bx
        wy -= by
        wz -= bz
        ekf = self._ekf
        if not self._started:
            if acc_m_s2 is None:
                return
            ax, ay, az = acc_m_s2
            for k, v in enumerate((ax, ay, az)):
                self._win[k] = [float(v)] * len(self._win[k])
            ekf.start(ax, ay, az)
            self._started = True
            self._tilt()
            return
        # step 2: high-pass on the gyroscope
        tau = self.coeffs["highpass_tau_s"]
        alpha = tau / (tau + t)
        px, py, pz = self._hp_x
        yx, yy, yz = self._hp_y
        hx = alpha * (yx + wx - px)
        hy = alpha * (yy + wy - py)
        hz = alpha * (yz + wz - pz)
        self._hp_x = [wx, wy, wz]
        self._hp_y = [hx, hy, hz]
        # step 3: EKF with the filtered gyroscope as control and the median-filtered accelerometer
        ekf.predict(hx, hy, hz, t)
        if acc_m_s2 is not None:
            ax, ay, az = acc_m_s2
            mx, my, mz = self._median(ax, ay, az)  # step 1
            ekf.correct(mx, my, mz)
        # step 4: merged tilt angles from the EKF gravity
        self._tilt()
        # step 5: heading by integration of the (filtered) gyroscope
        cp = math.cos(self._pitch)
        if abs(cp) < 1e-3:
            cp = math.copysign(1e-3, cp)
        yaw_rate = (hy * math.sin(self._roll) + hz * math.cos(self._roll)) / cp
        self._yaw = math.remainder(self._yaw + yaw_rate * t, math.tau)

    def _tilt(self) -> None:
        gx, gy, gz = self._ekf.g
        norm = math.sqrt(gx * gx + gy * gy + gz * gz)
        th = self.params.merge_threshold_g
        self._pitch = -merged_angle(gx, gz, norm, th)
        self._roll = merged_angle(gy, gz, norm, th)

    @property
    def quat(self) -> NDArray[np.float64]:
        return np.array(euler_zyx_quat(self._yaw, self._pitch, self._roll))

    @property
    def euler_zyx_rad(self) -> tuple[float, float, float]:
        """Current (yaw, pitch, roll), rad: the angles Algorithm 2 outputs."""
        return self._yaw, self._pitch, self._roll

    def get_state(self) -> dict[str, Any]:
        return {
            "ekf": self._ekf.get_state(),
            "win": [list(w) for w in self._win],
            "win_i": self._win_i,
            "hp_x": list(self._hp_x),
            "hp_y": list(self._hp_y),
            "started": self._started,
            "ypr": [self._yaw, self._pitch, self._roll],
            "bias": list(self._bias),
        }

    def set_state(self, state: Mapping[str, Any]) -> None:
        self._ekf.set_state(state["ekf"])
        self._win = [[float(v) for v in w] for w in state["win"]]
        self._win_i = int(state["win_i"])
        self._hp_x = [float(v) for v in state["hp_x"]]
        self._hp_y = [float(v) for v in state["hp_y"]]
        self._started = bool(state["started"])
        self._yaw, self._pitch, self._roll = (float(v) for v in state["ypr"])
        self._bias = tuple(float(v) for v in state["bias"])  # type: ignore[assignment]

    def seed_gyro_bias(self, bias_rad_s: ArrayLike, sigma_rad_s: float) -> None:
        bx, by, bz = (float(v) for v in np.asarray(bias_rad_s, dtype=np.float64))
        if self._started:
            # keep a running high-pass input continuous: the next input is corrected by the new bias
            # (before the first sample the filter starts from rest on the corrected signal)
            ox, oy, oz = self._bias
            px, py, pz = self._hp_x
            self._hp_x = [px + ox - bx, py + oy - by, pz + oz - bz]
        self._bias = (bx, by, bz)

    @property
    def bias_rad_s(self) -> NDArray[np.float64]:
        return np.array(self._bias)
