"""Walking kinematics: feet that stay planted in stance, swing forward with clearance, and a pelvis that bobs.

Per leg the gait cycle runs from heel strike (phase 0) through stance to toe off (phase
`STANCE_FRACTION`) and swing back to the next heel strike; the legs are half a cycle apart. The
shapes follow the normal-gait descriptions in Perry & Burnfield, "Gait Analysis: Normal and
Pathological Function", 2nd ed., SLACK 2010: stance 60-62 % of the cycle, pelvis highest at
mid-stance (two vertical oscillations per stride, ~2-3 cm), pelvis shifting ~2 cm towards the stance
leg, pelvic rotation and list of a few degrees, arms swinging opposite to the legs.

During stance the ankle moves backwards relative to the pelvis at the walking speed (and turns
against the body's turning), so it is still in the world; during swing it follows a C2 quintic
forward with the stance speed matched at both ends (no jerk at heel strike or toe off) and a smooth
lift that starts with heel rise late in stance. Knees come from inverse kinematics (the pelvis
height is scripted, the feet are targets). Everything ramps in over the first stride (`ramp_s`) so a
walk can start from standing, and ramps out over the last stride of a finite walk so it ends standing
(the blend into the next action then starts from a standing pose); during those strides the feet
slip a little.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bodypad.core.skeleton import Skeleton
from bodypad.sim.curves import bump, quintic_hermite, smootherstep
from bodypad.sim.posing import SIDE_SIGN, SIDES, hip_offsets_m, knees_for_pelvis, leg_extent_m, standing_feet_m

Array = NDArray[np.float64]

STANCE_FRACTION = 0.62
#: Phase at which the foot starts to rise (heel off, late stance).
HEEL_OFF_PHASE = 0.45
#: The walking pelvis height is set so that the most extended leg of a stride keeps this knee flexion
#: (the leg inverse kinematics stays away from full extension).
DESIGN_KNEE_RAD = np.radians(15.0)
#: Phase offset of each leg: the right heel strikes at t = 0, the left half a stride later.
PHASE_OFFSET = {"right": 0.0, "left": 0.5}


@dataclass(frozen=True)
class GaitParams:
    """cadence in steps per minute (two steps per stride), speed m/s (0 = in place), foot clearance m,
    turning rate rad/s (+ left)."""

    cadence_spm: float = 105.0
    speed_m_s: float = 0.0
    step_height_m: float = 0.12
    yaw_rate_rad_s: float = 0.0

    @property
    def stride_s(self) -> float:
        return 120.0 / self.cadence_spm

    @property
    def stride_m(self) -> float:
        return self.speed_m_s * self.stride_s


class Gait:
    """Walking DOFs as functions of local time since the walk began."""

    def __init__(self, skeleton: Skeleton, params: GaitParams, duration_s: float = np.inf) -> None:
        self.skeleton = skeleton
        self.params = params
        self.duration_s = duration_s
        self.ramp_s = min(params.stride_s, duration_s / 2)
        self.bob_m = 0.010 + 0.005 * min(params.speed_m_s, 2.0)
        # Lower the pelvis until the longest hip-to-ankle distance over a full-amplitude stride is the
        # design reach (two passes: the distance is close to linear in the drop).
        reach = float(leg_extent_m(skeleton, DESIGN_KNEE_RAD))
        tau = np.linspace(0.0, params.stride_s, 200, endpoint=False)
        self.drop_m = 0.0
        for _ in range(3):
            self.drop_m += self._longest_leg(tau) - reach

    def _longest_leg(self, tau: Array) -> float:
        """Longest hip-to-ankle distance over `tau` at full amplitude."""
        dofs = self._upper_dofs(tau, full=True)
        hips = hip_offsets_m(self.skeleton, dofs, len(tau))
        pelvis = np.column_stack([dofs["pelvis_dx"], dofs["pelvis_dy"], self._pelvis_z(tau, full=True)])
        home = standing_feet_m(self.skeleton)
        longest = 0.0
        for side in SIDES:
            offset = np.column_stack([dofs[f"{side}_foot_{c}"] for c in "xyz"])
            foot = home[side] + offset
            longest = max(longest, float(np.linalg.norm(foot - pelvis - hips[side], axis=1).max()))
        return longest

    def _pelvis_z(self, tau: Array, full: bool = False) -> Array:
        a = np.ones(len(tau)) if full else self.amplitude(tau)
        ph_r = self.phases(tau)["right"]
        return self.skeleton.pelvis_height_m - a * self.drop_m + a * self.bob_m * np.cos(4 * np.pi * (ph_r - 0.31))

    def amplitude(self, tau: Array) -> Array:
        """0 -> 1 over the first stride (gait initiation), 1 -> 0 over the last (gait termination)."""
        rise = smootherstep(tau / self.ramp_s)
        if np.isfinite(self.duration_s):
            rise = rise * (1.0 - smootherstep((tau - (self.duration_s - self.ramp_s)) / self.ramp_s))
        return rise

    def phases(self, tau: Array) -> dict[str, Array]:
        cycles = tau / self.params.stride_s
        return {side: np.mod(cycles + PHASE_OFFSET[side], 1.0) for side in SIDES}

    def velocity(self, tau: Array) -> tuple[Array, Array]:
        a = self.amplitude(tau)
        return self.params.speed_m_s * a, self.params.yaw_rate_rad_s * a

    def _stance_path(self, side: str, dt: Array) -> tuple[Array, Array]:
        """Heading-frame ankle position (x, y) `dt` seconds after heel strike, the foot still in the world.

        The root moves on an arc (speed v, turning rate r): a world-fixed point seen from it moves
        back and turns the other way.
        """
        v, r = self.params.speed_m_s, self.params.yaw_rate_rad_s
        x0 = STANCE_FRACTION * self.params.stride_m / 2
        y0 = SIDE_SIGN[side] * self.skeleton.lengths_m["hip_spacing_m"] / 2
        angle = r * dt
        # Root displacement since heel strike in the heel-strike heading frame: v (sin(r t), 1 - cos(r t)) / r.
        sinc = np.sinc(angle / np.pi)                 # sin(a)/a
        cosc = np.where(np.abs(angle) > 1e-9, (1 - np.cos(angle)) / np.where(angle == 0, 1, angle), angle / 2)
        px, py = x0 - v * dt * sinc, y0 - v * dt * cosc
        c, s = np.cos(angle), np.sin(angle)
        return c * px + s * py, -s * px + c * py

    def _stance_velocity(self, x: Array, y: Array) -> tuple[Array, Array]:
        """d/dt of `_stance_path` at a point (x, y): -r J p - (v, 0)."""
        v, r = self.params.speed_m_s, self.params.yaw_rate_rad_s
        return r * y - v, -r * x

    def foot(self, side: str, phase: Array) -> tuple[Array, Array, Array]:
        """Full-amplitude ankle offset from its standing place (forward, left; heading frame) and lift, m."""
        beta, stride_s = STANCE_FRACTION, self.params.stride_s
        home_y = SIDE_SIGN[side] * self.skeleton.lengths_m["hip_spacing_m"] / 2
        stance_x, stance_y = self._stance_path(side, phase * stride_s)
        # Swing: from where stance ended to the next heel-strike spot, speeds matched at both ends.
        end_x, end_y = self._stance_path(side, np.array(beta * stride_s))
        hs_x, hs_y = self._stance_path(side, np.array(0.0))
        v_end, v_hs = self._stance_velocity(end_x, end_y), self._stance_velocity(hs_x, hs_y)
        swing_s = (1.0 - beta) * stride_s
        s = (phase - beta) / (1.0 - beta)
        swing_x = quintic_hermite(s, [0.0, 1.0], [end_x, hs_x], [v_end[0] * swing_s, v_hs[0] * swing_s])
        swing_y = quintic_hermite(s, [0.0, 1.0], [end_y, hs_y], [v_end[1] * swing_s, v_hs[1] * swing_s])
        in_stance = phase < beta
        x = np.where(in_stance, stance_x, swing_x)
        y = np.where(in_stance, stance_y, swing_y) - home_y
        z = self.params.step_height_m * bump((phase - HEEL_OFF_PHASE) / (1.0 - HEEL_OFF_PHASE))
        return x, y, z

    def dofs(self, tau: Array) -> dict[str, Array]:
        dofs = self._upper_dofs(tau)
        knees = knees_for_pelvis(self.skeleton, dofs, len(tau), self._pelvis_z(tau))
        for side in SIDES:
            dofs[f"{side}_knee"] = knees[side]
        return dofs

    def _upper_dofs(self, tau: Array, full: bool = False) -> dict[str, Array]:
        """Every walking DOF but the knees (at full amplitude when `full`)."""
        n = len(tau)
        a = np.ones(n) if full else self.amplitude(tau)
        phase = self.phases(tau)
        ph_r = phase["right"]
        speed = self.params.speed_m_s
        dofs: dict[str, Array] = {
            "pelvis_dy": -0.02 * a * np.sin(2 * np.pi * (ph_r - 0.06)),
            "pelvis_yaw": np.radians(4.0) * a * np.cos(2 * np.pi * ph_r),
            "pelvis_roll": np.radians(3.0) * a * np.sin(2 * np.pi * (ph_r - 0.06)),
            "pelvis_pitch": np.radians(2.0 + 2.0 * min(speed, 2.0)) * a,
            "pelvis_dx": np.zeros(n),
        }
        dofs["trunk_yaw"] = -1.5 * dofs["pelvis_yaw"]
        dofs["trunk_pitch"] = np.radians(1.0) * a
        dofs["head_yaw"] = -0.5 * (dofs["trunk_yaw"] + dofs["pelvis_yaw"])
        for side in SIDES:
            x, y, z = self.foot(side, phase[side])
            dofs[f"{side}_foot_x"] = a * x
            dofs[f"{side}_foot_y"] = a * y
            dofs[f"{side}_foot_z"] = a * z
            # Arms swing opposite to the legs: this arm is forward when the other leg strikes.
            other = phase["left" if side == "right" else "right"]
            swing = np.radians(8.0 + 12.0 * min(speed, 1.5)) * np.cos(2 * np.pi * other)
            dofs[f"{side}_arm_elev"] = a * swing + np.radians(3.0)
            dofs[f"{side}_arm_plane"] = np.full(n, np.pi / 2)
            dofs[f"{side}_elbow"] = np.radians(15.0) + a * np.radians(8.0) * (1 + np.cos(2 * np.pi * other)) / 2
        return dofs

    def heel_strikes(self, tau_end: float) -> dict[str, Array]:
        """Local times of heel strikes in [0, tau_end) once the gait has reached half amplitude."""
        stride = self.params.stride_s
        out = {}
        for side in SIDES:
            first = (1.0 - PHASE_OFFSET[side]) % 1.0
            times = (first + np.arange(0, max(int(np.ceil(tau_end / stride)) + 1, 1), dtype=np.float64)) * stride
            times = times[times < tau_end]
            out[side] = times[self.amplitude(times) >= 0.5]
        return out
