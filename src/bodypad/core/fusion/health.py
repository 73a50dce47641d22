"""Per-sensor health: the settings, the start-up phases, the flags and the status a front-end reports.

`bodypad.core.fusion.sensor.SensorFusion` screens every sample with these settings before the filter
sees it (`bodypad.core.fusion.screen`). Nothing here raises on bad input: bad samples are skipped (or
partly used, as documented on `SensorFusion`), counted in `FusionStatus.counters` and shown in
`FusionStatus.flags`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum

from bodypad.core.frames import STANDARD_GRAVITY_M_S2
from bodypad.core.fusion.base import require


@dataclass(frozen=True)
class HealthParams:
    """Thresholds of the start-up and health checks; units in the names."""

    #: Length of the still period that gives the start-up gyroscope bias, s (VQF's own rest detection
    #: needs 1.5 s, so a 2 s start-up lets it estimate the bias from the same still period).
    still_min_s: float = 2.0
    #: During a still period every gyroscope sample stays within this distance of the period's running mean, rad/s.
    still_gyr_dev_rad_s: float = 0.05
    #: During a still period every accelerometer sample stays within this distance of the period's running mean, m/s².
    still_acc_dev_m_s2: float = 0.6
    #: A still period whose mean rate exceeds this is slow motion, not bias, rad/s (≈ 10 °/s).
    bias_max_rad_s: float = 0.175
    #: When start-up completes and the filter's "up" is further than this from the still period's mean
    #: accelerometer direction (tilt integrated from an unknown bias), the filter restarts there, deg.
    startup_realign_deg: float = 1.0
    #: A filter's own bias estimate within this distance of the still period's mean is kept, rad/s
    #: (≈ 0.1 °/s); a larger disagreement means it has not converged and the mean replaces it.
    bias_agree_rad_s: float = 0.0017
    #: Give up waiting for a still start after this long and run with no measured bias, s.
    startup_timeout_s: float = 15.0
    #: A component at or beyond this fraction of the full-scale range counts as saturated.
    saturation_fraction: float = 0.995
    #: Beyond this an accelerometer value is impossible (used when the range is unknown), m/s² (≈ 100 g).
    max_acc_m_s2: float = 1000.0
    #: Beyond this a gyroscope value is impossible (used when the range is unknown), rad/s (≈ 5700 °/s).
    max_gyr_rad_s: float = 100.0
    #: Identical consecutive samples (all six axes) for this long mean a stuck sensor, s.
    stuck_min_s: float = 0.25
    #: |acc| at rest further than this from g flags a bad accelerometer (or range setting), m/s².
    acc_norm_tol_m_s2: float = 1.0
    #: Gravity used for that check, m/s².
    gravity_m_s2: float = STANDARD_GRAVITY_M_S2
    #: A longer gap between samples is not integrated over (the motion in it is unknown), s.
    max_gap_s: float = 0.2
    #: No sample for this long (judged by the caller's clock, `SensorFusion.status_at`) is "stale", s.
    stale_after_s: float = 0.5
    #: After this many consecutive non-increasing timestamps the time line is re-anchored, samples.
    resync_after: int = 8
    #: Short-lived conditions (saturation, gap, bad time) stay flagged this long after the last one, s.
    flag_hold_s: float = 0.5

    def __post_init__(self) -> None:
        for name in ("still_min_s", "startup_realign_deg", "bias_agree_rad_s",
                     "still_gyr_dev_rad_s", "still_acc_dev_m_s2", "bias_max_rad_s",
                     "startup_timeout_s", "stuck_min_s", "acc_norm_tol_m_s2", "gravity_m_s2", "max_gap_s",
                     "max_acc_m_s2", "max_gyr_rad_s",
                     "stale_after_s", "flag_hold_s"):
            value = getattr(self, name)
            require(isinstance(value, int | float) and math.isfinite(value) and value > 0,
                    f"{name} must be > 0, got {value!r}")
        require(0.0 < self.saturation_fraction <= 1.0,
                f"saturation_fraction must be in (0, 1], got {self.saturation_fraction!r}")
        require(isinstance(self.resync_after, int) and self.resync_after >= 1,
                f"resync_after must be a whole number >= 1, got {self.resync_after!r}")


class Phase(StrEnum):
    """Where a sensor is in its life: no sample yet, start-up (user must keep still), running."""

    WAITING = "waiting"
    KEEP_STILL = "keep_still"
    RUNNING = "running"


# flags: present in FusionStatus.flags while the condition holds
NO_STILL_START = "no_still_start"  #: start-up timed out without a still period: gyro bias not measured
ACC_SATURATED = "acc_saturated"  #: accelerometer at full scale: tilt correction skipped
GYR_SATURATED = "gyr_saturated"  #: gyroscope at full scale: rotation under-measured, orientation suspect
STUCK = "stuck"  #: identical samples: the sensor is frozen, samples skipped
ACC_NORM_OFF = "acc_norm_off"  #: |acc| at rest far from g: accelerometer miscalibrated or wrong range
GAP = "gap"  #: samples missing (radio loss): the motion during the gap was not integrated
BAD_TIME = "bad_time"  #: timestamps going backwards or not finite: samples skipped
BAD_VALUE = "bad_value"  #: NaN, infinite or impossible values: samples skipped
STALE = "stale"  #: no sample for longer than stale_after_s (only from `status_at`)

#: Counter names in FusionStatus.counters.
COUNTERS = (
    "samples",  # every call
    "used",  # fed to the filter
    "bad_value",  # NaN/inf or impossible magnitudes in acc or gyr (skipped)
    "bad_time",  # timestamp not finite or not increasing (skipped)
    "time_resync",  # time line re-anchored after repeated bad timestamps
    "gaps",  # gaps longer than max_gap_s
    "acc_saturated",  # accelerometer saturated (gyro-only step)
    "gyr_saturated",  # gyroscope saturated (used clipped)
    "stuck",  # skipped as stuck
    "mag_missing",  # magnetometer expected but absent or not finite (6D step)
)


@dataclass(frozen=True)
class FusionStatus:
    """What a sensor's fusion reports next to its orientation."""

    phase: Phase
    flags: frozenset[str]
    counters: Mapping[str, int]
    #: The gyroscope bias the filter currently removes, rad/s (3,).
    bias_rad_s: tuple[float, float, float]
    #: Where that bias came from: "none", "startup" (still period), "filter" (estimated while running).
    bias_source: str
    #: Start-up progress towards a complete still period, 0..1 (1 once running).
    still_progress: float
    #: |acc| averaged over the last still period, m/s², or None before one.
    acc_norm_at_rest_m_s2: float | None
    #: Timestamp of the last sample accepted, s (sensor clock), or None.
    last_t_s: float | None
    #: True when the filter detects rest at the moment (VQF), None when the filter cannot tell.
    rest: bool | None = None

    @property
    def ok(self) -> bool:
        """Running with no flag raised."""
        return self.phase is Phase.RUNNING and not self.flags

    @property
    def message(self) -> str:
        """One line for a person: what is going on and, if needed, what to do."""
        if self.phase is Phase.WAITING:
            return "waiting for samples"
        parts = []
        if self.phase is Phase.KEEP_STILL:
            parts.append(f"keep still: measuring gyro bias ({round(100 * self.still_progress)}%)")
        text = {
            NO_STILL_START: "never held still at start-up: gyro bias not measured",
            ACC_SATURATED: "accelerometer saturated",
            GYR_SATURATED: "gyroscope saturated: orientation may be off",
            STUCK: "sensor stuck: repeating the same values",
            ACC_NORM_OFF: "accelerometer reads {:.2f} m/s² at rest (expected ≈ 9.81): check calibration/range",
            GAP: "samples missing",
            BAD_TIME: "bad timestamps",
            BAD_VALUE: "invalid values (NaN/inf)",
            STALE: "no data: sensor silent",
        }
        for flag in sorted(self.flags):
            t = text.get(flag, flag)
            if flag == ACC_NORM_OFF and self.acc_norm_at_rest_m_s2 is not None:
                t = t.format(self.acc_norm_at_rest_m_s2)
            parts.append(t)
        return "; ".join(parts) if parts else "ok"
