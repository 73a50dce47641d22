"""One sensor's fusion front-end: screen samples, apply the mount, start up, run a filter, report status.

The pipeline keeps one `SensorFusion` per sensor and calls ``update(t_s, acc_m_s2, gyr_rad_s, mag_uT)``
with each scaled sample (the HELLO full-scale ranges give the units, `bodypad.protocol.scaling`), then
reads `quat` (sensor-to-world, or mounted-frame-to-world when a mount is set; (w, x, y, z)) and
`status`. `update` never raises on bad input. Per sample, in this order (1-4 are the screening of
`bodypad.core.fusion.screen`):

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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core.frames import STANDARD_GRAVITY_M_S2, Mount
from bodypad.core.fusion import health as H
from bodypad.core.fusion.base import FusionConfigError, OrientationFilter, Vec3
from bodypad.core.fusion.registry import DEFAULT_FILTER, make_filter
from bodypad.core.fusion.screen import SampleScreen

_DEG = math.pi / 180.0
#: Shortest run of clean samples `SensorFusion.update_many` hands the filter in one call.
BATCH_MIN = 8
_KEEP_STILL = H.Phase.KEEP_STILL
#: A still block: (samples, start time s, sums of gyr rad/s x, y, z and acc m/s² x, y, z); none yet.
_NO_BLOCK = (0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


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


class SensorFusion:
    """Per-sensor fusion: sample screening (`screen.SampleScreen`), mount, start-up bias, one orientation filter.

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
        self.screen = SampleScreen(spec.rate_hz, spec.acc_range_m_s2, spec.gyr_range_rad_s, hp, self.filter.use_mag)
        # still periods: squared deviations from a block's mean, (rad/s)² and (m/s²)², and shortest length, s
        self._still_limits = (hp.still_gyr_dev_rad_s**2, hp.still_acc_dev_m_s2**2, hp.still_min_s)
        self._use_mag = self.filter.use_mag
        self._startup_timeout_s = hp.startup_timeout_s
        self._reset_front()

    # -- state ------------------------------------------------------------------------------------------
    def _reset_front(self) -> None:
        self.screen.reset()
        self._phase = H.Phase.WAITING
        self._t_first: float | None = None
        self._blk = _NO_BLOCK  # the still block being measured
        self._bias_source = "none"
        self._acc_norm_rest: float | None = None
        self._acc_norm_off = False
        self._no_still = False

    def reset(self) -> None:
        """Forget everything (a new sensor or a reconnect that should start over): filter and front-end."""
        self.filter.reset()
        self._reset_front()

    _FRONT_FIELDS = ("_phase", "_t_first", "_blk", "_bias_source", "_acc_norm_rest", "_acc_norm_off", "_no_still")

    def get_state(self) -> dict[str, Any]:
        """Snapshot of front-end and filter state (deep copy); `set_state` on a twin resumes identically."""
        front = {name: copy.deepcopy(getattr(self, name)) for name in self._FRONT_FIELDS}
        front["_phase"] = self._phase.value
        front["screen"] = self.screen.get_state()
        return {"front": front, "filter": self.filter.get_state()}

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Restore a snapshot from `get_state` (same spec, filter, params and mount)."""
        front = dict(state["front"])
        for name in self._FRONT_FIELDS:
            value = copy.deepcopy(front[name])
            if name == "_phase":
                value = H.Phase(value)
            setattr(self, name, value)
        self.screen.set_state(front["screen"])
        self.filter.set_state(state["filter"])

    # -- per sample ----------------------------------------------------------------------------------------
    def update(self, t_s: float, acc_m_s2: Vec3, gyr_rad_s: Vec3, mag_uT: Vec3 | None = None) -> bool:
        """Screen and fuse one sample: t (s, sensor clock), acc (3,) m/s², gyr (3,) rad/s, mag (3,) µT.

        Returns True when the sample reached the filter (possibly as a gyroscope-only step), False when it
        was skipped. Never raises on bad values.
        """
        # 1.-4. values, time, stuck, saturation
        dt_s, acc_ok, mag, discontinuous = self.screen.check(t_s, acc_m_s2, gyr_rad_s, mag_uT)
        if discontinuous:
            self._blk = _NO_BLOCK
        if dt_s is None:
            return False
        t = float(t_s)
        if self._t_first is None:
            self._t_first = t
            self._phase = _KEEP_STILL
        ax, ay, az = acc_m_s2
        gx, gy, gz = gyr_rad_s
        # 5. mount
        m = self.mount
        if m is not None:
            ax, ay, az = m.apply3(ax, ay, az)
            gx, gy, gz = m.apply3(gx, gy, gz)
            if mag is not None:
                mag = m.apply3(*mag)
        # 6. still periods: start-up bias and |acc| at rest
        if acc_ok:
            self._still_run(((t, gx, gy, gz, ax, ay, az),))
            acc = (ax, ay, az)
        else:
            self._blk = _NO_BLOCK
            acc = None
        if self._phase is _KEEP_STILL and t - self._t_first > self._startup_timeout_s:
            self._phase = H.Phase.RUNNING
            self._no_still = True
        # 7. filter
        self.filter.update(acc, (gx, gy, gz), mag, dt_s)
        return True

    def _still_run(self, rows: Sequence[Sequence[float]], until_done: bool = False) -> int:
        """Find still periods in consecutive samples (times increasing), each row (t_s, gyr_rad_s ×3,
        acc_m_s2 ×3) in the mounted frame.

        A sample within ``still_gyr_dev_rad_s`` and ``still_acc_dev_m_s2`` of the current block's mean
        joins the block (so postural sway around the mean stays "still"); any other starts a new block.
        A block that lasts ``still_min_s`` is a still period (`_still_done`). With `until_done`, stops
        before the first sample that would complete one, the state as after the sample before it.
        Returns how many samples it took."""
        gyr_dev2, acc_dev2, still_min_s = self._still_limits
        n, t0, s0, s1, s2, s3, s4, s5 = self._blk
        for row in rows:
            t, gx, gy, gz, ax, ay, az = row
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
                self._blk = (n, t0, s0, s1, s2, s3, s4, s5)
                return rows.index(row)  # times increase, so this row is the only one equal to it
            s0 += gx
            s1 += gy
            s2 += gz
            s3 += ax
            s4 += ay
            s5 += az
            n += 1
            if t - t0 >= still_min_s:
                self._still_done(n, (s0, s1, s2, s3, s4, s5))
                n = 0
        self._blk = (n, t0, s0, s1, s2, s3, s4, s5)
        return len(rows)

    def _still_many(self, t_s: NDArray[np.float64], gyr: NDArray[np.float64], acc: NDArray[np.float64],
                    until_done: bool = False) -> int:
        """`_still_run` over (N,) times and (N, 3) mounted arrays, walking only the stretches where a still
        period can end: the same blocks, still periods and state. `until_done` and the result as there.

        A sample further than twice a threshold from the sample before it (gyroscope or accelerometer)
        starts a new block whatever came before: a sample that joined a block lies within the threshold
        of the block's mean, and so does the mean after it, so the next sample within the threshold of
        that mean is within twice the threshold of it. Between two such breaks a block can only
        complete when the stretch lasts ``still_min_s``; other stretches are skipped. The first stretch
        (it continues the block from before) and the last (it leaves the state) are always walked."""
        n_rows = t_s.shape[0]
        if n_rows == 0:
            return 0
        gyr_dev2, acc_dev2, still_min_s = self._still_limits
        dg, da = np.diff(gyr, axis=0), np.diff(acc, axis=0)
        margin = 4.0 * (1.0 + 1e-9)  # (2·threshold)², kept clear of rounding
        breaks = (np.einsum("ij,ij->i", dg, dg) > margin * gyr_dev2) | \
            (np.einsum("ij,ij->i", da, da) > margin * acc_dev2)
        starts = [0, *(np.flatnonzero(breaks) + 1).tolist()]
        stops = [*starts[1:], n_rows]
        tl = t_s.tolist()
        rows = np.concatenate((t_s[:, None], gyr, acc), axis=1)
        final = len(starts) - 1
        for k, (a, b) in enumerate(zip(starts, stops, strict=True)):
            if k == 0 or k == final or tl[b - 1] - tl[a] >= still_min_s:
                if k:
                    self._blk = _NO_BLOCK  # a break: a new block starts here
                taken = self._still_run(rows[a:b].tolist(), until_done)
                if taken < b - a:
                    return a + taken
        return n_rows

    def _still_done(self, n: int, s: Sequence[float]) -> None:
        """A still period of `n` samples, `s` the sums of gyr (rad/s) and acc (m/s²): |acc| at rest, and the
        gyroscope bias while none is known (seeded, the filter's own kept, or the filter restarted)."""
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
    def update_many(self, t_s: ArrayLike, acc_m_s2: ArrayLike, gyr_rad_s: ArrayLike,
                    mag_uT: ArrayLike | None = None) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """`update` over (N,) times and (N, 3) acc, gyr and mag arrays (a missing magnetometer sample: NaN):
        the orientation after each sample (N, 4) and which samples reached the filter (N,), with the same
        numbers and state as N calls of `update`.

        A run of at least `BATCH_MIN` samples that needs none of the screening's corrections
        (`SampleScreen.clean_prefix`) goes to the filter's `update_batch` in one call, during start-up up
        to the sample that completes a still period or times out; the samples around it one by one.
        """
        t = np.asarray(t_s, dtype=np.float64)
        acc = np.asarray(acc_m_s2, dtype=np.float64)
        gyr = np.asarray(gyr_rad_s, dtype=np.float64)
        mag = None if mag_uT is None else np.asarray(mag_uT, dtype=np.float64)
        n = t.shape[0] if t.ndim == 1 else -1
        if n < 0 or acc.shape != (n, 3) or gyr.shape != (n, 3) or (mag is not None and mag.shape != (n, 3)):
            raise ValueError(f"expected t (N,), acc, gyr and mag (N, 3); got {t.shape}, {acc.shape}, {gyr.shape}"
                             f"{'' if mag is None else ', ' + str(mag.shape)}")
        quats = np.empty((n, 4))
        used = np.ones(n, dtype=bool)
        screen = self.screen
        i = 0
        while i < n:
            clean = screen.clean_prefix(t[i:], acc[i:], gyr[i:], None if mag is None else mag[i:]) \
                if n - i >= BATCH_MIN else 0
            if clean >= BATCH_MIN:
                j = i + clean
                taken = self._update_clean(quats[i:j], t[i:j], acc[i:j], gyr[i:j], None if mag is None else mag[i:j])
                i += taken
                if taken == clean:
                    continue
            # where a batch cannot start or had to stop: the next samples one by one
            j = min(n, i + BATCH_MIN)
            tl, al, gl = t[i:j].tolist(), acc[i:j].tolist(), gyr[i:j].tolist()
            ml = mag[i:j].tolist() if mag is not None else None
            f = self.filter
            for k in range(j - i):
                used[i + k] = self.update(tl[k], al[k], gl[k], None if ml is None else ml[k])
                quats[i + k] = f.quat
            i = j
        return quats, used

    def _update_clean(self, out: NDArray[np.float64], t_s: NDArray[np.float64], acc: NDArray[np.float64],
                      gyr: NDArray[np.float64], mag: NDArray[np.float64] | None) -> int:
        """`update` for samples `clean_prefix` admitted, in one filter call, orientations into `out`; returns
        how many it took. During start-up (or while the bias is unknown) that stops before the sample that
        completes a still period (which may seed the bias or restart the filter) or times out the start."""
        raw_acc, raw_gyr = acc, gyr  # the stuck check compares samples as they came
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
        dts = self.screen.take_clean(t_s, raw_acc[:n], raw_gyr[:n])
        out[:n] = self.filter.update_batch(acc, gyr, mag if self._use_mag else None, dts)
        return n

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
        """`health.COUNTERS` so far (a copy)."""
        return dict(self.screen.counts)

    @property
    def status(self) -> H.FusionStatus:
        """Status as of the last sample (no staleness: the filter has no clock; see `status_at`)."""
        return self._status(None)

    def status_at(self, now_s: float) -> H.FusionStatus:
        """Status as seen at ``now_s`` on the sensor's clock: adds ``stale`` when the sensor fell silent."""
        return self._status(now_s)

    def _status(self, now_s: float | None) -> H.FusionStatus:
        hp = self.health
        flags = self.screen.flags()
        ref = self.screen.t_last
        if self._acc_norm_off:
            flags.add(H.ACC_NORM_OFF)
        if self._no_still:
            flags.add(H.NO_STILL_START)
        if now_s is not None and (ref is None or now_s - ref > hp.stale_after_s):
            if ref is not None or self.screen.counts["samples"]:
                flags.add(H.STALE)
        bias = tuple(float(v) for v in self.filter.bias_rad_s)
        source = self._bias_source
        if source == "none" and self.filter.estimates_bias:
            source = "filter"
        if self._phase is H.Phase.RUNNING:
            progress = 1.0
        elif self._blk[0] and ref is not None:
            progress = min(1.0, (ref - self._blk[1]) / hp.still_min_s)
        else:
            progress = 0.0
        return H.FusionStatus(
            phase=self._phase,
            flags=frozenset(flags),
            counters=dict(self.screen.counts),
            bias_rad_s=bias,  # type: ignore[arg-type]
            bias_source=source,
            still_progress=progress,
            acc_norm_at_rest_m_s2=self._acc_norm_rest,
            last_t_s=ref,
            rest=self.filter.rest_detected,
        )
