"""The paper's filter: an extended Kalman filter whose state is gravity in the sensor frame.

Kasthuri Arachchi, Xiang, Kumara, Wu, Shih, "Motion Tracking by Sensors for Real-time Human Skeleton
Animation", Int. J. on Advances in ICT for Emerging Regions, 2016, §II-C and §III-E (equations written
out in ``shared/paper/NOTES.md``):

- state ``g_s = [g_x, g_y, g_z]ᵀ``, gravity as the accelerometer sees it at rest, m/s² (sensor frame);
- control input: the gyroscope ``ω_s`` (rad/s); process model, eq. (11)/(12):
  ``g_s(t+T) = g_s(t) − T·(ω_s(t) × g_s(t))``, i.e. eq. (2) with the Jacobian
  ``F = ∂g(t+T)/∂g(t) = I − T·[ω_s]×`` and ``B·u = T·[g_s]×·ω_s``;
- measurement: the accelerometer, eq. (13): ``a_s(t) = g_s(t) + n(t)`` (``H = I``; linear acceleration
  is part of the noise n);
- gain and covariance update, eq. (4)/(5): ``K = P Hᵀ (H P Hᵀ + R)⁻¹``, ``P ← (I − K H) P``.

Noise models (the paper leaves Q and R to the user): ``R = σ_a²·I`` and
``Q = (T·σ_ω)²·[g]×[g]×ᵀ + σ_w²·T·I``, the gyroscope noise pushed through ``B`` plus a small random walk.
With ``H = I`` and ``R = r·I`` the update has a closed form: ``S = P + r·I``, ``K = I − r·S⁻¹`` and
``P ← r·K``; that is what `GravityEkf.correct` computes.

The EKF yields inclination only (gravity has no heading). `GravityEkfFilter` ("paper-ekf") adds the
heading by gyroscope integration: it integrates the orientation quaternion with the gyroscope and, each
sample, tilts it (about a horizontal world axis, so the heading is untouched) until its "up" agrees with
the EKF's gravity. Without a magnetometer that heading is relative and drifts with the gyroscope bias.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core.fusion.base import OrientationFilter, Vec3, require


@dataclass(frozen=True)
class GravityEkfParams:
    """Noise settings of the gravity EKF (eq. 2–5, 11–13). σ are standard deviations."""

    #: Gyroscope noise σ_ω per sample, rad/s (drives Q through B = T·[g]×).
    gyr_noise_rad_s: float = 0.01
    #: Random-walk σ_w of the gravity state, m/s² per √s (model error, e.g. residual gyro bias).
    gravity_walk_m_s2: float = 0.05
    #: Accelerometer noise σ_a, m/s², including linear acceleration (R = σ_a²·I, eq. 13).
    acc_noise_m_s2: float = 1.5
    #: Initial state σ, m/s² (P₀ = σ₀²·I).
    initial_sigma_m_s2: float = 2.0

    def __post_init__(self) -> None:
        for name in ("gyr_noise_rad_s", "gravity_walk_m_s2", "acc_noise_m_s2", "initial_sigma_m_s2"):
            value = getattr(self, name)
            require(math.isfinite(value) and value >= 0, f"{name} must be >= 0, got {value!r}")
        require(self.acc_noise_m_s2 > 0, "acc_noise_m_s2 must be > 0")


class GravityEkf:
    """The bare EKF of eq. (2)–(5), (11)–(13): gravity ``g`` (3,) m/s² and its covariance ``P`` (3, 3).

    Plain Python floats (P as its six upper-triangle entries) so a per-sample step costs a few µs.
    """

    __slots__ = ("g", "p", "initialized", "_gyr_var", "_walk_var", "_r", "_p0")

    def __init__(self, params: GravityEkfParams) -> None:
        self._gyr_var = params.gyr_noise_rad_s**2
        self._walk_var = params.gravity_walk_m_s2**2
        self._r = params.acc_noise_m_s2**2
        self._p0 = params.initial_sigma_m_s2**2
        self.reset()

    def reset(self) -> None:
        self.g = [0.0, 0.0, 0.0]
        # P as (p00, p01, p02, p11, p12, p22)
        self.p = [self._p0, 0.0, 0.0, self._p0, 0.0, self._p0]
        self.initialized = False

    def start(self, ax: float, ay: float, az: float) -> None:
        """Initialise the state from a first accelerometer sample (m/s²)."""
        self.g = [ax, ay, az]
        p0 = self._p0
        self.p = [p0, 0.0, 0.0, p0, 0.0, p0]
        self.initialized = True

    def predict(self, wx: float, wy: float, wz: float, t: float) -> None:
        """Process model, eq. (11)/(12): ``g ← g − T·(ω × g)``; ``P ← F P Fᵀ + Q`` with ``F = I − T[ω]×``."""
        gx, gy, gz = self.g
        a = t * wx
        b = t * wy
        c = t * wz
        self.g = [gx - (b * gz - c * gy), gy - (c * gx - a * gz), gz - (a * gy - b * gx)]
        p00, p01, p02, p11, p12, p22 = self.p
        # F = [[1, c, -b], [-c, 1, a], [b, -a, 1]]; A = F P
        a00 = p00 + c * p01 - b * p02
        a01 = p01 + c * p11 - b * p12
        a02 = p02 + c * p12 - b * p22
        a10 = -c * p00 + p01 + a * p02
        a11 = -c * p01 + p11 + a * p12
        a12 = -c * p02 + p12 + a * p22
        a20 = b * p00 - a * p01 + p02
        a21 = b * p01 - a * p11 + p12
        a22 = b * p02 - a * p12 + p22
        # Q = (T σ_ω)² (|g|² I − g gᵀ) + σ_w² T I
        qg = t * t * self._gyr_var
        qd = qg * (gx * gx + gy * gy + gz * gz) + self._walk_var * t
        # P' = A Fᵀ + Q (upper triangle)
        self.p = [
            a00 + c * a01 - b * a02 + qd - qg * gx * gx,
            -c * a00 + a01 + a * a02 - qg * gx * gy,
            b * a00 - a * a01 + a02 - qg * gx * gz,
            -c * a10 + a11 + a * a12 + qd - qg * gy * gy,
            b * a10 - a * a11 + a12 - qg * gy * gz,
            b * a20 - a * a21 + a22 + qd - qg * gz * gz,
        ]

    def correct(self, ax: float, ay: float, az: float) -> None:
        """Measurement update, eq. (13) with (4)/(5): ``K = P (P + R)⁻¹``, ``g ← g + K (a − g)``, ``P ← (I − K) P``."""
        r = self._r
        p00, p01, p02, p11, p12, p22 = self.p
        s00 = p00 + r
        s11 = p11 + r
        s22 = p22 + r
        c00 = s11 * s22 - p12 * p12
        c01 = p02 * p12 - p01 * s22
        c02 = p01 * p12 - p02 * s11
        c11 = s00 * s22 - p02 * p02
        c12 = p01 * p02 - s00 * p12
        c22 = s00 * s11 - p01 * p01
        det = s00 * c00 + p01 * c01 + p02 * c02
        f = r / det
        # K = I − r S⁻¹ (symmetric, since S = P + r I commutes with P)
        k00 = 1.0 - f * c00
        k01 = -f * c01
        k02 = -f * c02
        k11 = 1.0 - f * c11
        k12 = -f * c12
        k22 = 1.0 - f * c22
        gx, gy, gz = self.g
        ex = ax - gx
        ey = ay - gy
        ez = az - gz
        self.g = [
            gx + k00 * ex + k01 * ey + k02 * ez,
            gy + k01 * ex + k11 * ey + k12 * ez,
            gz + k02 * ex + k12 * ey + k22 * ez,
        ]
        # (I − K) P = r S⁻¹ P = r K
        self.p = [r * k00, r * k01, r * k02, r * k11, r * k12, r * k22]

    def get_state(self) -> dict[str, Any]:
        return {"g": list(self.g), "p": list(self.p), "initialized": self.initialized}

    def set_state(self, state: Mapping[str, Any]) -> None:
        self.g = [float(v) for v in state["g"]]
        self.p = [float(v) for v in state["p"]]
        self.initialized = bool(state["initialized"])


def integrate_quat(
    w: float, x: float, y: float, z: float, gx: float, gy: float, gz: float, t: float
) -> tuple[float, float, float, float]:
    """``q ⊗ exp(ω·T/2)``: strapdown integration of a body rate (rad/s) over ``t`` s, exact for constant ω."""
    n = math.sqrt(gx * gx + gy * gy + gz * gz)
    half = 0.5 * n * t
    if half < 1e-12:
        return w, x, y, z
    c = math.cos(half)
    s = math.sin(half) / n
    dx = s * gx
    dy = s * gy
    dz = s * gz
    return (
        w * c - x * dx - y * dy - z * dz,
        w * dx + x * c + y * dz - z * dy,
        w * dy - x * dz + y * c + z * dx,
        w * dz + x * dy - y * dx + z * c,
    )


def tilt_to(
    w: float, x: float, y: float, z: float, ux: float, uy: float, uz: float
) -> tuple[float, float, float, float]:
    """Rotate sensor-to-world ``q`` about a horizontal world axis so that sensor-frame up ``u`` maps to +z.

    The heading (rotation about world z) is left as it is; ``u`` need not be unit length.
    """
    # v = q ⊗ u ⊗ q*: v = u + 2w (p × u) + 2 p × (p × u), p = (x, y, z)
    tx = 2.0 * (y * uz - z * uy)
    ty = 2.0 * (z * ux - x * uz)
    tz = 2.0 * (x * uy - y * ux)
    vx = ux + w * tx + (y * tz - z * ty)
    vy = uy + w * ty + (z * tx - x * tz)
    vz = uz + w * tz + (x * ty - y * tx)
    n = math.sqrt(vx * vx + vy * vy + vz * vz)
    if n == 0.0:
        return w, x, y, z
    vx /= n
    vy /= n
    vz /= n
    # shortest arc from v to +z: (1 + v_z, v_y, −v_x, 0), normalised
    cw = 1.0 + vz
    if cw < 1e-9:  # upside down: half turn about world x
        cw, cx, cy = 0.0, 1.0, 0.0
    else:
        cx = vy
        cy = -vx
        cn = math.sqrt(cw * cw + cx * cx + cy * cy)
        cw /= cn
        cx /= cn
        cy /= cn
    # q_c ⊗ q with q_c = (cw, cx, cy, 0)
    qw = cw * w - cx * x - cy * y
    qx = cw * x + cx * w + cy * z
    qy = cw * y - cx * z + cy * w
    qz = cw * z + cx * y - cy * x
    n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    return qw / n, qx / n, qy / n, qz / n


class GravityEkfFilter(OrientationFilter):
    """"paper-ekf": the gravity EKF (eq. 2–5, 11–13) for inclination, gyroscope integration for heading."""

    name = "paper-ekf"
    Params = GravityEkfParams
    summary = "the paper's gravity EKF (eq. 2-5, 11-13): inclination; heading by gyro integration"

    params: GravityEkfParams

    def _derive(self, params: GravityEkfParams) -> Mapping[str, float]:
        self._ekf = GravityEkf(params)
        return {"r_m2_s4": params.acc_noise_m_s2**2, "dt_s": self.dt_s}

    def reset(self) -> None:
        self._ekf.reset()
        self._q = (1.0, 0.0, 0.0, 0.0)
        self._bias = (0.0, 0.0, 0.0)

    def update(
        self,
        acc_m_s2: Vec3 | None,
        gyr_rad_s: Vec3,
        mag_uT: Vec3 | None = None,
        dt_s: float | None = None,
    ) -> None:
        t = self.dt_s if dt_s is None else dt_s
        ekf = self._ekf
        bx, by, bz = self._bias
        wx, wy, wz = gyr_rad_s
        wx -= bx
        wy -= by
        wz -= bz
        if not ekf.initialized:
            if acc_m_s2 is None:
                return
            ax, ay, az = acc_m_s2
            ekf.start(ax, ay, az)
            self._q = tilt_to(1.0, 0.0, 0.0, 0.0, ax, ay, az)
            return
        ekf.predict(wx, wy, wz, t)
        if acc_m_s2 is not None:
            ax, ay, az = acc_m_s2
            ekf.correct(ax, ay, az)
        w, x, y, z = integrate_quat(*self._q, wx, wy, wz, t)
        gx, gy, gz = ekf.g
        self._q = tilt_to(w, x, y, z, gx, gy, gz)

    @property
    def quat(self) -> NDArray[np.float64]:
        return np.array(self._q)

    @property
    def gravity_m_s2(self) -> NDArray[np.float64]:
        """The EKF state g_s, (3,) m/s², sensor frame."""
        return np.array(self._ekf.g)

    def get_state(self) -> dict[str, Any]:
        return {"ekf": self._ekf.get_state(), "q": list(self._q), "bias": list(self._bias)}

    def set_state(self, state: Mapping[str, Any]) -> None:
        self._ekf.set_state(state["ekf"])
        self._q = tuple(float(v) for v in state["q"])  # type: ignore[assignment]
        self._bias = tuple(float(v) for v in state["bias"])  # type: ignore[assignment]

    def seed_gyro_bias(self, bias_rad_s: ArrayLike, sigma_rad_s: float) -> None:
        bx, by, bz = (float(v) for v in np.asarray(bias_rad_s, dtype=np.float64))
        self._bias = (bx, by, bz)

    @property
    def bias_rad_s(self) -> NDArray[np.float64]:
        return np.array(self._bias)
