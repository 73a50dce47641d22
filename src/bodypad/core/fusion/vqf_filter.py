"""The default filter: VQF, with rest detection and gyroscope bias estimation on.

D. Laidig and T. Seel, "VQF: Highly Accurate IMU Orientation Estimation with Bias Estimation and Magnetic
Disturbance Rejection", Information Fusion 91, 2023, 187–204, doi:10.1016/j.inffus.2022.10.014; the
`vqf` package (C++ with a Python wrapper). 6D (no magnetometer; heading relative, starting at zero)
or 9D (with magnetometer, heading to magnetic north, magnetic disturbance rejection).

VQF runs at a fixed sampling period ``1 / rate_hz``. A sample that arrives after ``dt_s`` is integrated
exactly by scaling the gyroscope reading by ``dt_s / (n·Ts)`` over ``n = round(dt_s / Ts)`` steps
(``n − 1`` gyroscope-only steps, holding the rate, then the full step), so jitter and short gaps
do not bend the heading.

`offline_quat` wraps the non-causal offline VQF for recordings (replay, analysis) where the whole
signal is known; it is not usable in real time.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import vqf as _vqf
from numpy.typing import ArrayLike, NDArray

from bodypad.core.fusion.base import OrientationFilter, Vec3, _batch_inputs, require


@dataclass(frozen=True)
class VqfParams:
    """VQF tuning (defaults are the published ones). Times in s, rates in °/s as VQF documents them."""

    #: Accelerometer low-pass time constant (tilt correction), s.
    tau_acc_s: float = 3.0
    #: Magnetometer correction time constant (heading), s.
    tau_mag_s: float = 9.0
    #: Gyroscope bias estimation during rest.
    rest_bias_est: bool = True
    #: Gyroscope bias estimation during motion.
    motion_bias_est: bool = True
    #: Magnetic disturbance detection and rejection (9D only).
    mag_dist_rejection: bool = True
    #: Minimum time at rest before it counts as rest, s.
    rest_min_s: float = 1.5
    #: Rest threshold on the gyroscope deviation, °/s.
    rest_th_gyr_dps: float = 2.0
    #: Rest threshold on the accelerometer deviation, m/s².
    rest_th_acc_m_s2: float = 0.5
    #: Initial bias uncertainty, °/s.
    bias_sigma_init_dps: float = 0.5
    #: Largest gyroscope bias VQF will estimate, per axis, °/s (VQF's published default, for calibrated
    #: gyroscopes). Consumer MEMS parts ship with zero-rate offsets of several °/s (MPU-6050: ±20 °/s,
    #: PS-MPU-6000A §6.1): a larger bias measured at start-up and seeded raises the clip to 1.5 times it.
    bias_clip_dps: float = 2.0

    def __post_init__(self) -> None:
        for name in ("tau_acc_s", "tau_mag_s", "rest_min_s", "rest_th_gyr_dps", "rest_th_acc_m_s2",
                     "bias_sigma_init_dps", "bias_clip_dps"):
            value = getattr(self, name)
            require(math.isfinite(value) and value > 0, f"{name} must be > 0, got {value!r}")

    def vqf_kwargs(self) -> dict[str, Any]:
        """The same settings under the `vqf` package's parameter names."""
        return dict(
            tauAcc=self.tau_acc_s,
            tauMag=self.tau_mag_s,
            restBiasEstEnabled=self.rest_bias_est,
            motionBiasEstEnabled=self.motion_bias_est,
            magDistRejectionEnabled=self.mag_dist_rejection,
            restMinT=self.rest_min_s,
            restThGyr=self.rest_th_gyr_dps,
            restThAcc=self.rest_th_acc_m_s2,
            biasSigmaInit=self.bias_sigma_init_dps,
            biasClip=self.bias_clip_dps,
        )


class VqfFilter(OrientationFilter):
    """VQF (doi:10.1016/j.inffus.2022.10.014) behind the bodypad filter interface."""

    name = "vqf"
    Params = VqfParams
    supports_mag = True
    estimates_bias = True
    summary = "VQF (Laidig & Seel 2023): 6D/9D, rest detection, gyro bias and magnetic disturbance rejection"

    params: VqfParams

    def _derive(self, params: VqfParams) -> Mapping[str, Any]:
        self._bias_clip_dps = params.bias_clip_dps
        self._vqf = _vqf.VQF(self.dt_s, **params.vqf_kwargs())
        # reused input buffers (VQF copies what it needs)
        self._gyr = np.zeros(3)
        self._acc = np.zeros(3)
        self._mag = np.zeros(3)
        return self._vqf.coeffs

    def reset(self) -> None:
        self._vqf.resetState()

    def update(
        self,
        acc_m_s2: Vec3 | None,
        gyr_rad_s: Vec3,
        mag_uT: Vec3 | None = None,
        dt_s: float | None = None,
    ) -> None:
        v = self._vqf
        gyr = self._gyr
        gyr[0], gyr[1], gyr[2] = gyr_rad_s
        if dt_s is not None:
            ts = self.dt_s
            if abs(dt_s - ts) > 1e-9 * ts:
                n = max(1, round(dt_s / ts))
                gyr *= dt_s / (n * ts)
                for _ in range(n - 1):
                    v.updateGyr(gyr)
        if acc_m_s2 is None:
            v.updateGyr(gyr)
            return
        acc = self._acc
        acc[0], acc[1], acc[2] = acc_m_s2
        if mag_uT is not None and self.use_mag:
            mag = self._mag
            mag[0], mag[1], mag[2] = mag_uT
            v.update(gyr, acc, mag)
        else:
            v.update(gyr, acc)

    def update_batch(
        self,
        acc_m_s2: ArrayLike,
        gyr_rad_s: ArrayLike,
        mag_uT: ArrayLike | None = None,
        dt_s: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """(N, 3) arrays -> (N, 4), in compiled code (same numbers as `update`) unless a step spans more than
        one sampling period: a jittered step is integrated as `update` does it, by scaling its rate
        reading by ``dt_s / Ts``."""
        acc, gyr, mag, dts = _batch_inputs(acc_m_s2, gyr_rad_s, mag_uT, dt_s)
        if dts is not None:
            ts = self.dt_s
            off = np.abs(dts - ts) > 1e-9 * ts
            if off.any():
                if np.any(np.maximum(1.0, np.round(dts[off] / ts)) != 1.0):
                    return super().update_batch(acc, gyr, mag, dts)
                gyr = gyr * np.where(off, dts / ts, 1.0)[:, None]
        if acc.shape[0] == 0:
            return np.empty((0, 4))
        if mag is not None and self.use_mag:
            return self._vqf.updateBatch(gyr, acc, mag)["quat9D"]
        return self._vqf.updateBatch(gyr, acc)["quat6D"]

    @property
    def quat(self) -> NDArray[np.float64]:
        return self._vqf.getQuat9D() if self.use_mag else self._vqf.getQuat6D()

    def get_state(self) -> dict[str, Any]:
        return {"vqf": copy.deepcopy(self._vqf.state), "bias_clip_dps": self._bias_clip_dps}

    def set_state(self, state: Mapping[str, Any]) -> None:
        self._set_bias_clip(float(state.get("bias_clip_dps", self.params.bias_clip_dps)))
        self._vqf.state = copy.deepcopy(dict(state["vqf"]))

    def _set_bias_clip(self, clip_dps: float) -> None:
        """Rebuild VQF with another bias clip (it has no setter), carrying its state over."""
        if clip_dps == self._bias_clip_dps:
            return
        state = self._vqf.state
        self._vqf = _vqf.VQF(self.dt_s, **{**self.params.vqf_kwargs(), "biasClip": clip_dps})
        self._vqf.state = state
        self._bias_clip_dps = clip_dps

    def seed_gyro_bias(self, bias_rad_s: ArrayLike, sigma_rad_s: float) -> None:
        bias = np.array(bias_rad_s, dtype=np.float64)
        largest_dps = float(np.degrees(np.abs(bias).max()))
        if largest_dps > self._bias_clip_dps:
            self._set_bias_clip(1.5 * largest_dps)
        self._vqf.setBiasEstimate(bias, float(sigma_rad_s))

    @property
    def bias_rad_s(self) -> NDArray[np.float64]:
        return self._vqf.getBiasEstimate()[0]

    @property
    def rest_detected(self) -> bool:
        return bool(self._vqf.getRestDetected())

    @property
    def mag_disturbed(self) -> bool:
        """True while VQF rejects the magnetometer as disturbed (9D)."""
        return bool(self._vqf.getMagDistDetected())


def offline_quat(
    acc_m_s2: ArrayLike,
    gyr_rad_s: ArrayLike,
    mag_uT: ArrayLike | None,
    rate_hz: float,
    params: VqfParams | None = None,
) -> NDArray[np.float64]:
    """Non-causal (offline) VQF over a whole recording: (N, 3) arrays -> (N, 4) sensor-to-world quaternions.

    Uses future samples, so only for recordings (replay, analysis), never for live input. 9D when
    ``mag_uT`` is given, else 6D.
    """
    acc, gyr, mag, _ = _batch_inputs(acc_m_s2, gyr_rad_s, mag_uT, None)
    kwargs = (params or VqfParams()).vqf_kwargs()
    out = _vqf.offlineVQF(gyr, acc, mag, 1.0 / float(rate_hz), kwargs)
    return out["quat9D"] if mag is not None else out["quat6D"]
