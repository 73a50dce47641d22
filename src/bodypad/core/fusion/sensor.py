"""One sensor's fusion front-end: screen samples, apply the mount, start up, run a filter, report status.

The pipeline keeps one `SensorFusion` per sensor and calls ``update(t_s, acc_m_s2, gyr_rad_s, mag_uT)``
with each scaled sample (the HELLO full-scale ranges give the units, `bodypad.protocol.scaling`), then
reads `quat` (sensor-to-world, or mounted-frame-to-world when a mount is set; (w, x, y, z)) and
`status`. `update` never raises on bad input. Per sample, in this order:

1. **values**: NaN, infinite or impossible (beyond the full scale, or ``max_acc_m_s2`` /
   ``max_gyr_rad_s`` when the range is unknown) acc/gyr → skipped, ``bad_value``;
2. **time**: a timestamp that is not finite or does not increase → skipped, ``bad_time``; after
   ``resync_after`` such samples in a row the time line is re-anchored (``time_resync``), so one wild
   timestamp cannot stall a sensor. A step longer than ``max_gap_s`` (lost packets, a sensor that went
   silent and came back) is counted in ``gaps`` and not integrated over (the motion in it is unknown);
3. **stuck**: the same six values for ``stuck_min_s`` → skipped, ``stuck``;
4. **saturation** (when the ranges are known): a saturated accelerometer is left out of the step
   (gyroscope-only step, ``acc_saturated``); a saturated gyroscope is used as clipped, the best lower
   bound of the true rate (skipping it would lose even more rotation), and flagged ``gyr_saturated``;
5. **mount**: acc, gyr and mag are remapped to the mounted frame (`bodypad.core.frames.Mount`);
6. **start-up**: until the first still period of ``still_min_s`` the phase is ``keep_still``; its mean
   gyroscope rate becomes the starting bias (``seed_gyro_bias``) and the phase turns ``running``. A filter
   that detects rest and estimates the bias itself (VQF) and already does so in that still period keeps
   its own estimate. After ``startup_timeout_s`` without a still period it runs anyway, flagged
   ``no_still_start``. Every later still period checks |acc| against g (``acc_norm_off``);
7. the **filter** step, with the measured time step.

A sensor that goes silent is seen by the caller's clock: `status_at` flags it ``stale``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core.frames import STANDARD_GRAVITY_M_S2, Mount
from bodypad.core.fusion import health as H
from bodypad.core.fusion.base import FusionConfigError, OrientationFilter, Vec3
from bodypad.core.fusion.registry import DEFAULT_FILTER, make_filter

_DEG = math.pi / 180.0
#: Shortest run of clean samples `SensorFusion.update_many` hands the filter in one call.
BATCH_MIN = 8
_KEEP_STILL = H.Phase.KEEP_STILL


@dataclass(frozen=True)
class SensorSpec:
    """What fusion needs to know about a sensor: nominal rate and, when known, full-scale ranges."""

    rate_hz: float
    has_mag: bool = False
    acc_range_m_s2: float | None = None
    gyr_range_rad_s: float | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.rate_hz, int | float) and math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise FusionConfigError(f"rate_hz must be a positive number of Hz, got {self.rate_hz!r}")
        for name in ("acc_range_m_s2", "gyr_range_rad_s"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise FusionConfigError(f"{name} must be > 0 or None, got {v!r}")

    @classmethod
    def from_hello(cls, hello: Any, gravity_m_s2: float = STANDARD_GRAVITY_M_S2) -> SensorSpec:
        """From a HELLO packet's fields (``odr_hz``, ``acc_range_g``, ``gyr_range_dps``, ``has_mag``)."""
        return cls(
            rate_hz=float(hello.odr_hz),
            has_mag=bool(hello.has_mag),
            acc_range_m_s2=float(hello.acc_range_g) * gravity_m_s2 if hello.acc_range_g else None,
            gyr_range_rad_s=float(hello.gyr_range_dps) * _DEG if hello.gyr_range_dps else None,
        )


def _zero_counters() -> dict[str, int]:
    return dict.fromkeys(H.COUNTERS, 0)


class SensorFusion:
    """Per-sensor fusion: health screening, mount, start-up bias, one orientation filter.

    ``filter`` is a registered name (``"vqf"``, ``"paper-ekf"``, ``"paper-alg2"``) or a ready filter;
    9D is used when the sensor has a magnetometer and the filter supports it. ``mount`` is a mount
    string (``"+X-Z+Y"``) or `Mount`.
    """

    def __init__(
        self,
        spec: SensorSpec,
        filter: str | OrientationFilter = DEFAULT_FILTER,
        *,
        mount: str | Mount | None = None,
        filter_params: Mapping[str, Any] | Any = None,
        health: H.HealthParams | None = None,
    ) -> None:
        self.spec = spec
        if isinstance(filter, OrientationFilter):
            if filter_params is not None:
                raise FusionConfigError("filter_params apply to a filter given by name only")
            self.filter = filter
        else:
            self.filter = make_filter(filter, spec.rate_hz, use_mag=spec.has_mag, params=filter_params)
        self.mount = Mount.parse(mount) if isinstance(mount, str) else mount
        if self.mount is not None and self.mount.is_identity:
            self.mount = None
        self.health = health or H.HealthParams()
        hp = self.health
        self._dt_nominal = 1.0 / spec.rate_hz
        self._acc_sat = None if spec.acc_range_m_s2 is None else spec.acc_range_m_s2 * hp.saturation_fraction
        self._gyr_sat = None if spec.gyr_range_rad_s is None else spec.gyr_range_rad_s * hp.saturation_fraction
        # beyond the full scale (a little margin) or, unknown range, beyond physical plausibility
        self._acc_max = hp.max_acc_m_s2 if spec.acc_range_m_s2 is None else 1.05 * spec.acc_range_m_s2
        self._gyr_max = hp.max_gyr_rad_s if spec.gyr_range_rad_s is None else 1.05 * spec.gyr_range_rad_s
        self._stuck_n = max(8, math.ceil(hp.stuck_min_s * spec.rate_hz))
        self._gyr_dev2 = hp.still_gyr_dev_rad_s**2
        self._acc_dev2 = hp.still_acc_dev_m_s2**2
        self._use_mag = self.filter.use_mag
        self._max_gap_s = hp.max_gap_s
        self._resync_after = hp.resync_after
        self._startup_timeout_s = hp.startup_timeout_s
        self._still_min_s = hp.still_min_s
        self._reset_front()

    # -- state ------------------------------------------------------------------------------------------
    def _reset_front(self) -> None:
        self._counts = _zero_counters()
        self._phase = H.Phase.WAITING
        self._t_first: float | None = None
        self._t_last: float | None = None
        self._bad_t_run = 0
        self._prev: tuple[float, ...] | None = None
        self._same_run = 0
        # still block: first sample (gyr, acc), start time, count, sums
        self._blk_n = 0
        self._blk_t0 = 0.0
        self._blk_sum = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        self._bias_source = "none"
        self._acc_norm_rest: float | None = None
        self._acc_norm_off = False
        self._no_still = False
        # last time (sensor clock) each short-lived condition was seen
        self._seen: dict[str, float] = {}
        self._stuck_now = False

    def reset(self) -> None:
        """Forget everything (a new sensor or a reconnect that should start over): filter and front-end."""
        self.filter.reset()
        self._reset_front()

    _FRONT_FIELDS = ("_counts", "_phase", "_t_first", "_t_last", "_bad_t_run", "_prev", "_same_run", "_blk_n",
                     "_blk_t0", "_blk_sum", "_bias_source", "_acc_norm_rest", "_acc_norm_off",
                     "_no_still", "_seen", "_stuck_now")

    def get_state(self) -> dict[str, Any]:
        """Snapshot of front-end and filter state (deep copy); `set_state` on a twin resumes identically."""
        front = {name: copy.deepcopy(getattr(self, name)) for name in self._FRONT_FIELDS}
        front["_phase"] = self._phase.value
        return {"front": front, "filter": self.filter.get_state()}

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Restore a snapshot from `get_state` (same spec, filter, params and mount)."""
        front = dict(state["front"])
        for name in self._FRONT_FIELDS:
            value = copy.deepcopy(front[name])
            if name == "_phase":
                value = H.Phase(value)
            setattr(self, name, value)
        self.filter.set_state(state["filter"])

    # -- per sample ----------------------------------------------------------------------------------------
    def update(self, t_s: float, acc_m_s2: Vec3, gyr_rad_s: Vec3, mag_uT: Vec3 | None = None) -> bool:
        """Screen and fuse one sample: t (s, sensor clock), acc (3,) m/s², gyr (3,) rad/s, mag (3,) µT.

        Returns True when the sample reached the filter (possibly as a gyroscope-only step), False when it
        was skipped. Never raises on bad values.
        """
        c = self._counts
        c["samples"] += 1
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
        if not finite:
            c["bad_value"] += 1
            self._seen[H.BAD_VALUE] = self._t_last if self._t_last is not None else 0.0
            return False
        # 2. time
        last = self._t_last
        if t - t != 0.0:
            c["bad_time"] += 1
            self._seen[H.BAD_TIME] = last if last is not None else 0.0
            return False
        dt = self._dt_nominal
        if last is None:
            self._t_first = t
            self._phase = H.Phase.KEEP_STILL
        else:
            step = t - last
            if step <= 0.0:
                self._bad_t_run += 1
                self._seen[H.BAD_TIME] = last
                if self._bad_t_run < self._resync_after:
                    c["bad_time"] += 1
                    return False
                c["time_resync"] += 1
                self._blk_n = 0
            elif step > self._max_gap_s:
                c["gaps"] += 1
                self._seen[H.GAP] = t
                self._blk_n = 0
            else:
                dt = step
        self._bad_t_run = 0
        self._t_last = t
        # 3. stuck
        cur = (ax, ay, az, gx, gy, gz)
        if cur == self._prev:
            self._same_run += 1
            if self._same_run >= self._stuck_n:
                c["stuck"] += 1
                self._stuck_now = True
                self._blk_n = 0
                return False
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
        # 5. mount
        m = self.mount
        if m is not None:
            ax, ay, az = m.apply3(ax, ay, az)
            gx, gy, gz = m.apply3(gx, gy, gz)
            if mag is not None:
                mag = m.apply3(*mag)
        # 6. still periods: start-up bias and |acc| at rest
        if acc_ok:
            self._still(t, gx, gy, gz, ax, ay, az)
            acc = (ax, ay, az)
        else:
            self._blk_n = 0
            acc = None
        if self._phase is _KEEP_STILL and t - self._t_first > self._startup_timeout_s:  # type: ignore[operator]
            self._phase = H.Phase.RUNNING
            self._no_still = True
        # 7. filter
        self.filter.update(acc, (gx, gy, gz), mag, dt)
        c["used"] += 1
        return True

    def _still(self, t: float, gx: float, gy: float, gz: float, ax: float, ay: float, az: float) -> None:
        n = self._blk_n
        if n:
            # distance from the block's running mean, so postural sway around the mean stays "still"
            r = self._blk_sum
            k = 1.0 / n
            d0 = gx - r[0] * k
            d1 = gy - r[1] * k
            d2 = gz - r[2] * k
            e0 = ax - r[3] * k
            e1 = ay - r[4] * k
            e2 = az - r[5] * k
            if d0 * d0 + d1 * d1 + d2 * d2 > self._gyr_dev2 or e0 * e0 + e1 * e1 + e2 * e2 > self._acc_dev2:
                n = 0
        if n == 0:
            self._blk_sum = [gx, gy, gz, ax, ay, az]
            self._blk_t0 = t
            self._blk_n = 1
            return
        s = self._blk_sum
        s[0] += gx
        s[1] += gy
        s[2] += gz
        s[3] += ax
        s[4] += ay
        s[5] += az
        n += 1
        self._blk_n = n
        if t - self._blk_t0 >= self._still_min_s:
            self._still_done(n, s)
            self._blk_n = 0

    def _still_many(self, t_s: NDArray[np.float64], gyr: NDArray[np.float64], acc: NDArray[np.float64],
                    until_done: bool = False) -> int:
        """`_still` for consecutive samples (mounted): the same blocks and still periods, walked only where
        one can end. With `until_done`, stops before the first sample that would complete a still period
        (the state as after the sample before it); returns how many samples it took.

        A sample further than twice a threshold from the sample before it (gyroscope or accelerometer)
        starts a new block whatever came before: a sample that joined a block lies within the threshold
        of the block's mean, and so does the mean after it, so the next sample within the threshold of
        that mean is within twice the threshold of it. Between two such breaks a block can only
        complete when the stretch lasts ``still_min_s``; other stretches are skipped. The first stretch
        (it continues the block from before) and the last (it leaves the state) are always walked."""
        n_rows = t_s.shape[0]
        if n_rows == 0:
            return 0
        dg, da = np.diff(gyr, axis=0), np.diff(acc, axis=0)
        margin = 4.0 * (1.0 + 1e-9)  # (2·threshold)², kept clear of rounding
        breaks = (np.einsum("ij,ij->i", dg, dg) > margin * self._gyr_dev2) | \
            (np.einsum("ij,ij->i", da, da) > margin * self._acc_dev2)
        starts = [0, *(np.flatnonzero(breaks) + 1).tolist()]
        stops = [*starts[1:], n_rows]
        tl = t_s.tolist()
        last = len(starts) - 1
        for k, (a, b) in enumerate(zip(starts, stops, strict=True)):
            if k == 0 or k == last or tl[b - 1] - tl[a] >= self._still_min_s:
                if k:
                    self._blk_n = 0  # a break: a new block starts here
                taken = self._still_run(tl[a:b], gyr[a:b].tolist(), acc[a:b].tolist(), until_done)
                if taken < b - a:
                    return a + taken
        return n_rows

    def _still_run(self, t_s: list[float], gyr: list[list[float]], acc: list[list[float]],
                   until_done: bool = False) -> int:
        """`_still` for consecutive samples (times increasing), the block kept in local variables: the same
        numbers. `until_done`: see `_still_many`. Returns how many samples it took."""
        gyr_dev2, acc_dev2, still_min_s = self._gyr_dev2, self._acc_dev2, self._still_min_s
        n, t0 = self._blk_n, self._blk_t0
        s0, s1, s2, s3, s4, s5 = self._blk_sum
        taken = len(t_s)
        for t, (gx, gy, gz), (ax, ay, az) in zip(t_s, gyr, acc, strict=True):
            if n:
                k = 1.0 / n
                d0 = gx - s0 * k
                d1 = gy - s1 * k
                d2 = gz - s2 * k
                e0 = ax - s3 * k
                e1 = ay - s4 * k
                e2 = az - s5 * k
                if d0 * d0 + d1 * d1 + d2 * d2 > gyr_dev2 or e0 * e0 + e1 * e1 + e2 * e2 > acc_dev2:
                    n = 0
            if n == 0:
                s0, s1, s2, s3, s4, s5 = gx, gy, gz, ax, ay, az
                t0 = t
                n = 1
                continue
            if until_done and t - t0 >= still_min_s:
                taken = t_s.index(t)
                break
            s0 += gx
            s1 += gy
            s2 += gz
            s3 += ax
            s4 += ay
            s5 += az
            n += 1
            if t - t0 >= still_min_s:
                self._still_done(n, [s0, s1, s2, s3, s4, s5])
                n = 0
        self._blk_n, self._blk_t0 = n, t0
        self._blk_sum = [s0, s1, s2, s3, s4, s5]
        return taken

    def _still_done(self, n: int, s: list[float]) -> None:
        hp = self.health
        bx, by, bz = s[0] / n, s[1] / n, s[2] / n
        if math.sqrt(bx * bx + by * by + bz * bz) > hp.bias_max_rad_s:
            return  # a slow steady turn, not a bias
        ax, ay, az = s[3] / n, s[4] / n, s[5] / n
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        self._acc_norm_rest = norm
        self._acc_norm_off = abs(norm - hp.gravity_m_s2) > hp.acc_norm_tol_m_s2
        starting = self._phase is H.Phase.KEEP_STILL
        # How far the filter's "up" is from the still period's mean accelerometer direction: the tilt
        # integrated while the gyroscope bias was unknown (bias × start-up time).
        qw, qx, qy, qz = (float(v) for v in self.filter.quat)
        up = (2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))
        cos_tilt = (up[0] * ax + up[1] * ay + up[2] * az) / norm if norm > 0 else 1.0
        drifted = starting and cos_tilt < math.cos(hp.startup_realign_deg * _DEG)
        if self._bias_source == "none" or drifted:
            # A filter that estimates its bias itself (VQF) keeps its estimate when it agrees with the
            # still period's mean (or, after a start-up timeout, when there is no mean to compare);
            # otherwise, and after a restart, the mean is the best estimate there is.
            fx, fy, fz = (float(v) for v in self.filter.bias_rad_s)
            agrees = math.sqrt((fx - bx) ** 2 + (fy - by) ** 2 + (fz - bz) ** 2) < hp.bias_agree_rad_s
            own = self.filter.estimates_bias and not drifted and (self._no_still or agrees)
            # the residual spread of the mean is σ/√n; 0.1 °/s is a floor for temperature drift
            sigma = max(0.1 * _DEG, hp.still_gyr_dev_rad_s / math.sqrt(n))
            if drifted:
                # start the filter afresh at this still moment: its inclination snaps to the accelerometer
                self.filter.reset()
            if not own:
                self.filter.seed_gyro_bias((bx, by, bz), sigma)
            self._bias_source = "filter" if own else "startup"
            self._no_still = False
        if starting:
            self._phase = H.Phase.RUNNING

    # -- batches -----------------------------------------------------------------------------------------
    def update_many(self, t_s: NDArray[np.float64], acc_m_s2: NDArray[np.float64], gyr_rad_s: NDArray[np.float64],
                    mag_uT: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """`update` over (N,) times and (N, 3) float arrays: the orientation after each sample (N, 4), and
        the same state as N calls of `update` leave.

        A run of at least `BATCH_MIN` samples that needs none of the front-end's corrections (values
        finite, in range and unsaturated; time steps positive and within ``max_gap_s``; no repeated
        sample; every magnetometer value present when used) goes to the filter's `update_batch` in one
        call, during start-up up to the sample that completes a still period or times out; the samples
        around it one by one.
        """
        n = t_s.shape[0]
        quats = np.empty((n, 4))
        i = 0
        while i < n:
            clean = self._clean_prefix(t_s[i:], acc_m_s2[i:], gyr_rad_s[i:], None if mag_uT is None else mag_uT[i:]) \
                if n - i >= BATCH_MIN else 0
            if clean >= BATCH_MIN:
                j = i + clean
                taken = self._update_clean(quats[i:j], t_s[i:j], acc_m_s2[i:j], gyr_rad_s[i:j],
                                           None if mag_uT is None else mag_uT[i:j])
                i += taken
                if taken == clean:
                    continue
            # where a batch cannot start or had to stop: the next samples one by one
            j = min(n, i + BATCH_MIN)
            tl, al, gl = t_s[i:j].tolist(), acc_m_s2[i:j].tolist(), gyr_rad_s[i:j].tolist()
            ml = mag_uT[i:j].tolist() if mag_uT is not None else None
            f = self.filter
            for k in range(j - i):
                self.update(tl[k], al[k], gl[k], None if ml is None else ml[k])
                quats[i + k] = f.quat
            i = j
        return quats

    def _clean_prefix(self, t_s: NDArray[np.float64], acc: NDArray[np.float64], gyr: NDArray[np.float64],
                      mag: NDArray[np.float64] | None) -> int:
        """How many leading samples `update_many` may give the filter without the per-sample front-end."""
        if self._t_last is None:
            return 0
        amax, gmax = np.abs(acc).max(axis=1), np.abs(gyr).max(axis=1)
        steps = np.diff(t_s, prepend=self._t_last)
        ok = (amax <= self._acc_max) & (gmax <= self._gyr_max) & (steps > 0.0) & (steps <= self._max_gap_s)
        if self._acc_sat is not None:
            ok &= amax < self._acc_sat
        if self._gyr_sat is not None:
            ok &= gmax < self._gyr_sat
        if self._use_mag:
            if mag is None:
                return 0
            ok &= np.isfinite(mag).all(axis=1)
        rows = np.concatenate([acc, gyr], axis=1)
        ok[1:] &= (rows[1:] != rows[:-1]).any(axis=1)
        if self._prev is not None and tuple(rows[0].tolist()) == self._prev:
            ok[0] = False
        # NaN compares False everywhere above, so non-finite values and times are not ok
        return int(ok.argmin()) if not ok.all() else int(ok.shape[0])

    def _update_clean(self, out: NDArray[np.float64], t_s: NDArray[np.float64], acc: NDArray[np.float64],
                      gyr: NDArray[np.float64], mag: NDArray[np.float64] | None) -> int:
        """`update` for samples `_clean_prefix` admitted, in one filter call, orientations into `out`; returns
        how many it took. During start-up (or while the bias is unknown) that stops before the sample that
        completes a still period (which may seed the bias or restart the filter) or times out the start."""
        last_raw = (acc, gyr)  # the stuck check compares samples as they came
        m = self.mount
        if m is not None:
            acc, gyr = m.apply(acc), m.apply(gyr)
            if mag is not None:
                mag = m.apply(mag)
        n = t_s.shape[0]
        if self._phase is H.Phase.RUNNING and self._bias_source != "none":
            self._still_many(t_s, gyr, acc)
        else:
            if self._phase is _KEEP_STILL:
                late = np.flatnonzero(t_s - self._t_first > self._startup_timeout_s)
                n = int(late[0]) if late.size else n
            n = self._still_many(t_s[:n], gyr[:n], acc[:n], until_done=True)
            if n == 0:
                return 0
            t_s, acc, gyr = t_s[:n], acc[:n], gyr[:n]
            mag = None if mag is None else mag[:n]
        c = self._counts
        c["samples"] += n
        c["used"] += n
        dts = np.diff(t_s, prepend=self._t_last)
        self._bad_t_run = 0
        self._t_last = float(t_s[-1])
        self._prev = tuple(last_raw[0][n - 1].tolist() + last_raw[1][n - 1].tolist())
        self._same_run = 0
        self._stuck_now = False
        out[:n] = self.filter.update_batch(acc, gyr, mag if self._use_mag else None, dts)
        return n

    def update_batch(
        self, t_s: ArrayLike, acc_m_s2: ArrayLike, gyr_rad_s: ArrayLike, mag_uT: ArrayLike | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """`update` over (N,) times and (N, 3) arrays; returns the orientation after each sample (N, 4)
        and which samples reached the filter (N,) — the same numbers as calling `update` per row."""
        t = np.asarray(t_s, dtype=np.float64)
        acc = np.asarray(acc_m_s2, dtype=np.float64)
        gyr = np.asarray(gyr_rad_s, dtype=np.float64)
        n = t.shape[0]
        if acc.shape != (n, 3) or gyr.shape != (n, 3):
            raise ValueError(f"expected t (N,), acc and gyr (N, 3); got {t.shape}, {acc.shape}, {gyr.shape}")
        mag = None if mag_uT is None else np.asarray(mag_uT, dtype=np.float64)
        quat = np.empty((n, 4))
        used = np.zeros(n, dtype=bool)
        tl = t.tolist()
        al = acc.tolist()
        gl = gyr.tolist()
        ml = mag.tolist() if mag is not None else None
        f = self.filter
        for i in range(n):
            used[i] = self.update(tl[i], al[i], gl[i], None if ml is None else ml[i])
            quat[i] = f.quat
        return quat, used

    # -- outputs -------------------------------------------------------------------------------------------
    @property
    def quat(self) -> NDArray[np.float64]:
        """Orientation (4,), (w, x, y, z), mounted-frame-to-world; identity before the first sample."""
        return self.filter.quat

    @property
    def phase(self) -> H.Phase:
        return self._phase

    @property
    def counters(self) -> dict[str, int]:
        return dict(self._counts)

    @property
    def status(self) -> H.FusionStatus:
        """Status as of the last sample (no staleness: the filter has no clock; see `status_at`)."""
        return self._status(None)

    def status_at(self, now_s: float) -> H.FusionStatus:
        """Status as seen at ``now_s`` on the sensor's clock: adds ``stale`` when the sensor fell silent."""
        return self._status(now_s)

    def _status(self, now_s: float | None) -> H.FusionStatus:
        hp = self.health
        flags: set[str] = set()
        ref = self._t_last
        if ref is not None:
            for name, seen in self._seen.items():
                if ref - seen <= hp.flag_hold_s:
                    flags.add(name)
        if self._stuck_now and self._same_run >= self._stuck_n:
            flags.add(H.STUCK)
        if self._acc_norm_off:
            flags.add(H.ACC_NORM_OFF)
        if self._no_still:
            flags.add(H.NO_STILL_START)
        if now_s is not None and (ref is None or now_s - ref > hp.stale_after_s):
            if ref is not None or self._counts["samples"]:
                flags.add(H.STALE)
        bias = tuple(float(v) for v in self.filter.bias_rad_s)
        source = self._bias_source
        if source == "none" and self.filter.estimates_bias:
            source = "filter"
        if self._phase is H.Phase.RUNNING:
            progress = 1.0
        elif self._blk_n and ref is not None:
            progress = min(1.0, (ref - self._blk_t0) / hp.still_min_s)
        else:
            progress = 0.0
        return H.FusionStatus(
            phase=self._phase,
            flags=frozenset(flags),
            counters=dict(self._counts),
            bias_rad_s=bias,  # type: ignore[arg-type]
            bias_source=source,
            still_progress=progress,
            acc_norm_at_rest_m_s2=self._acc_norm_rest,
            last_t_s=ref,
            rest=self.filter.rest_detected,
        )
