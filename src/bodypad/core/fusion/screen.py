"""Sample screening: which of a sensor's samples are usable, used clipped or skipped, and how many of each.

`SampleScreen.check` judges one sample, steps 1-4 of `bodypad.core.fusion.sensor` (values, time, stuck,
saturation; plus the magnetometer's presence); `clean_prefix` finds, in (N,) / (N, 3) arrays, the leading
samples that need none of those corrections and `take_clean` accounts for them. Every sample is counted in
`counts` (`health.COUNTERS`); the short-lived conditions are held as `flags`. Never raises on bad input.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bodypad.core.fusion import health as H
from bodypad.core.fusion.base import Vec3

#: `check`'s verdicts on a skipped sample: one that leaves the data continuous, and one that breaks it (stuck).
SKIP = (None, False, None, False)
SKIP_BREAK = (None, False, None, True)


class SampleScreen:
    """Screening of one sensor's samples against its full-scale ranges and `health.HealthParams`.

    ``acc_range_m_s2`` / ``gyr_range_rad_s``: the full scales, or None when unknown (then only
    ``max_acc_m_s2`` / ``max_gyr_rad_s`` bound the values and nothing counts as saturated); ``use_mag``:
    whether the filter takes magnetometer samples (their absence is then counted).
    """

    _FIELDS = ("counts", "t_last", "_bad_t_run", "_prev", "_same_run", "_stuck_now", "_seen")

    def __init__(self, rate_hz: float, acc_range_m_s2: float | None, gyr_range_rad_s: float | None,
                 health: H.HealthParams, use_mag: bool) -> None:
        hp = health
        self._dt_nominal = 1.0 / rate_hz
        self._acc_sat = None if acc_range_m_s2 is None else acc_range_m_s2 * hp.saturation_fraction
        self._gyr_sat = None if gyr_range_rad_s is None else gyr_range_rad_s * hp.saturation_fraction
        # beyond the full scale (a little margin) or, unknown range, beyond physical plausibility
        self._acc_max = hp.max_acc_m_s2 if acc_range_m_s2 is None else 1.05 * acc_range_m_s2
        self._gyr_max = hp.max_gyr_rad_s if gyr_range_rad_s is None else 1.05 * gyr_range_rad_s
        self._stuck_n = max(8, math.ceil(hp.stuck_min_s * rate_hz))
        self._max_gap_s = hp.max_gap_s
        self._resync_after = hp.resync_after
        self._flag_hold_s = hp.flag_hold_s
        self._use_mag = use_mag
        self.reset()

    def reset(self) -> None:
        """Forget every sample seen."""
        self.counts = dict.fromkeys(H.COUNTERS, 0)
        #: Time of the last sample accepted, s (sensor clock), or None before the first.
        self.t_last: float | None = None
        self._bad_t_run = 0
        self._prev: tuple[float, ...] | None = None
        self._same_run = 0
        self._stuck_now = False
        self._seen: dict[str, float] = {}  # last time (sensor clock) each short-lived condition was seen

    def get_state(self) -> dict[str, Any]:
        """Snapshot (deep copy); `set_state` on a twin resumes identically."""
        return {name: copy.deepcopy(getattr(self, name)) for name in self._FIELDS}

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Restore a snapshot from `get_state` (same ranges and params)."""
        for name in self._FIELDS:
            setattr(self, name, copy.deepcopy(state[name]))

    def check(self, t_s: float, acc_m_s2: Vec3, gyr_rad_s: Vec3,
              mag_uT: Vec3 | None) -> tuple[float | None, bool, Vec3 | None, bool]:
        """Judge one sample: t (s), acc (3,) m/s², gyr (3,) rad/s, mag (3,) µT or None.

        Returns ``(dt_s, acc_ok, mag_uT, discontinuous)``: the time step to integrate over, s (the nominal
        period after a gap or a time resync), or None when the sample is to be skipped (`SKIP`,
        `SKIP_BREAK`); whether the accelerometer is unsaturated; the magnetometer sample when used and
        finite, else None; whether the data do not continue from the sample before (a gap, a time resync,
        a stuck run), so that no still period may span them.
        """
        c = self.counts
        c["samples"] += 1
        last = self.t_last
        try:
            ax, ay, az = acc_m_s2
            gx, gy, gz = gyr_rad_s
            t = float(t_s)
            s = ax + ay + az + gx + gy + gz
            amax = max(abs(ax), abs(ay), abs(az))
            gmax = max(abs(gx), abs(gy), abs(gz))
            finite = s - s == 0.0 and amax <= self._acc_max and gmax <= self._gyr_max
        except (TypeError, ValueError):
            finite = False
        # 1. values
        if not finite:
            c["bad_value"] += 1
            self._seen[H.BAD_VALUE] = last if last is not None else 0.0
            return SKIP
        # 2. time
        if t - t != 0.0:
            c["bad_time"] += 1
            self._seen[H.BAD_TIME] = last if last is not None else 0.0
            return SKIP
        dt = self._dt_nominal
        discontinuous = False
        if last is not None:
            step = t - last
            if step <= 0.0:
                self._bad_t_run += 1
                self._seen[H.BAD_TIME] = last
                if self._bad_t_run < self._resync_after:
                    c["bad_time"] += 1
                    return SKIP
                c["time_resync"] += 1
                discontinuous = True
            elif step > self._max_gap_s:
                c["gaps"] += 1
                self._seen[H.GAP] = t
                discontinuous = True
            else:
                dt = step
        self._bad_t_run = 0
        self.t_last = t
        # 3. stuck
        cur = (ax, ay, az, gx, gy, gz)
        if cur == self._prev:
            self._same_run += 1
            if self._same_run >= self._stuck_n:
                c["stuck"] += 1
                self._stuck_now = True
                return SKIP_BREAK
        else:
            self._prev = cur
            self._same_run = 0
            self._stuck_now = False
        # 4. saturation
        acc_ok = True
        lim = self._acc_sat
        if lim is not None and amax >= lim:
            acc_ok = False
            c["acc_saturated"] += 1
            self._seen[H.ACC_SATURATED] = t
        lim = self._gyr_sat
        if lim is not None and gmax >= lim:
            c["gyr_saturated"] += 1
            self._seen[H.GYR_SATURATED] = t
        mag = None
        if self._use_mag:
            try:
                mx, my, mz = mag_uT  # type: ignore[misc]
                sm = mx + my + mz
                if sm - sm == 0.0:
                    mag = (mx, my, mz)
            except (TypeError, ValueError):
                pass
            if mag is None:
                c["mag_missing"] += 1
        c["used"] += 1
        return dt, acc_ok, mag, discontinuous

    def clean_prefix(self, t_s: NDArray[np.float64], acc_m_s2: NDArray[np.float64], gyr_rad_s: NDArray[np.float64],
                     mag_uT: NDArray[np.float64] | None) -> int:
        """How many leading samples of (N,) / (N, 3) arrays `check` would pass unchanged: values finite, in
        range and unsaturated; time steps positive and within ``max_gap_s``; no repeated sample; every
        magnetometer value present when used. 0 before the first sample."""
        if self.t_last is None:
            return 0
        amax, gmax = np.abs(acc_m_s2).max(axis=1), np.abs(gyr_rad_s).max(axis=1)
        steps = np.diff(t_s, prepend=self.t_last)
        ok = (amax <= self._acc_max) & (gmax <= self._gyr_max) & (steps > 0.0) & (steps <= self._max_gap_s)
        if self._acc_sat is not None:
            ok &= amax < self._acc_sat
        if self._gyr_sat is not None:
            ok &= gmax < self._gyr_sat
        if self._use_mag:
            if mag_uT is None:
                return 0
            ok &= np.isfinite(mag_uT).all(axis=1)
        rows = np.concatenate([acc_m_s2, gyr_rad_s], axis=1)
        ok[1:] &= (rows[1:] != rows[:-1]).any(axis=1)
        if self._prev is not None and tuple(rows[0].tolist()) == self._prev:
            ok[0] = False
        # NaN compares False everywhere above, so non-finite values and times are not ok
        return int(ok.argmin()) if not ok.all() else int(ok.shape[0])

    def take_clean(self, t_s: NDArray[np.float64], acc_m_s2: NDArray[np.float64],
                   gyr_rad_s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Account for samples `clean_prefix` admitted, as `check` on each would; returns their time steps (N,) s."""
        n = t_s.shape[0]
        c = self.counts
        c["samples"] += n
        c["used"] += n
        dts = np.diff(t_s, prepend=self.t_last)
        self._bad_t_run = 0
        self.t_last = float(t_s[-1])
        self._prev = tuple(acc_m_s2[-1].tolist() + gyr_rad_s[-1].tolist())
        self._same_run = 0
        self._stuck_now = False
        return dts

    def flags(self) -> set[str]:
        """The conditions seen within ``flag_hold_s`` of the last sample, and ``stuck`` while it lasts."""
        out: set[str] = set()
        ref = self.t_last
        if ref is not None:
            hold = self._flag_hold_s
            for name, seen in self._seen.items():
                if ref - seen <= hold:
                    out.add(name)
        if self._stuck_now and self._same_run >= self._stuck_n:
            out.add(H.STUCK)
        return out
