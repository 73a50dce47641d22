"""A simulated body wearing IMUs: raw int16 samples to send, and the ground truth to score against.

`Simulation` ties a `Motion` (scenario or BVH clip) to a set of sensor placements, mountings and an
IMU error model. It produces samples in pages of one second of ticks; each page draws its noise,
jitter and packet losses from its own random stream (seeded by the seed and the page number), so
the samples do not depend on how a caller slices time into reads: the same seed gives the same
values whatever the block sizes. Offset random walks are carried from page to page.

Tick k is nominally at ``k / rate_hz`` seconds; each sensor actually samples (and stamps) at that
time plus its jitter; the ideal signal at the jittered time is interpolated linearly between the
neighbouring ticks (jitter is microseconds, the signal changes over milliseconds).

Ground truth: `truth(t_s)` (segment orientations, joint positions, sensor poses), `ideal(t_s)`
(noise-free sensor signals), `events` and `heel_strikes_s` from the motion.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from bodypad.core.skeleton import JOINTS, SEGMENT_NAMES
from bodypad.sim.imu import ImuSignals, sensor_signals
from bodypad.sim.motion import Event, Motion, kinematics
from bodypad.sim.placement import PAPER_PLACEMENT, Placement, mounting
from bodypad.sim.sensor_model import MAG_RANGE_UT, ImuErrorModel, SensorErrors, preset, quantise

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Dropout:
    """Sensor `sensor_id` sends nothing from `start_s` up to `end_s` (out of radio range, say)."""

    sensor_id: int
    start_s: float
    end_s: float


@dataclass(frozen=True)
class SampleBlock:
    """Samples for ticks ``ticks`` (N,) and S sensors.

    t_s (N,) nominal tick times; t_sample_s (N, S) actual sample times (jittered); acc, gyr, mag
    (N, S, 3) int16 counts at the simulation's full-scale ranges; sent (N, S) False where the
    sample is lost (packet loss or a dropout).
    """

    ticks: NDArray[np.int64]
    t_s: Array
    t_sample_s: Array
    acc: NDArray[np.int16]
    gyr: NDArray[np.int16]
    mag: NDArray[np.int16]
    sent: NDArray[np.bool_]


@dataclass(frozen=True)
class Truth:
    """True state at N times: pelvis_m (N, 3); segment_quat (N, 14, 4) scalar-first segment->world in
    `SEGMENT_NAMES` order; joint_m (N, 15, 3) in `JOINTS` order; sensor_quat (N, S, 4) sensor->world;
    sensor_m (N, S, 3)."""

    t_s: Array
    pelvis_m: Array
    segment_quat: Array
    joint_m: Array
    sensor_quat: Array
    sensor_m: Array

    segment_names: tuple[str, ...] = SEGMENT_NAMES
    joint_names: tuple[str, ...] = JOINTS


class Simulation:
    """Sensors on a moving body. See the module docstring."""

    def __init__(self, motion: Motion, *, rate_hz: float = 200.0, n_sensors: int = 10,
                 placements: Sequence[Placement] = PAPER_PLACEMENT, noise: str | ImuErrorModel = "mpu6050",
                 jitter_us: float | None = None, seed: int = 0, mount: str | Array = "random",
                 acc_range_g: int = 16, gyr_range_dps: int = 2000, mag_range_uT: int = MAG_RANGE_UT,
                 loss: float = 0.0, dropouts: Sequence[Dropout] = ()) -> None:
        if not 1 <= n_sensors <= len(placements):
            raise ValueError(f"n_sensors must be 1..{len(placements)}, got {n_sensors}")
        self.motion = motion
        self.rate_hz = float(rate_hz)
        self.placements = tuple(placements[:n_sensors])
        self.sensor_names = {i: p.name for i, p in enumerate(self.placements)}
        self.seed = seed
        self.model = noise if isinstance(noise, ImuErrorModel) else preset(noise, jitter_us)
        if isinstance(noise, ImuErrorModel) and jitter_us is not None:
            raise ValueError("give jitter_us inside the error model")
        self.mount_quat = mounting(mount, n_sensors, seed) if isinstance(mount, str) else np.asarray(mount, float)
        self.acc_range_g, self.gyr_range_dps, self.mag_range_uT = acc_range_g, gyr_range_dps, mag_range_uT
        self.loss = loss
        self.dropouts = tuple(dropouts)
        self.page_ticks = max(1, int(round(self.rate_hz)))
        self._segments = [p.segment for p in self.placements]
        self._positions = np.array([p.position_m(motion.skeleton) for p in self.placements])
        self._reset()

    # --- ground truth ------------------------------------------------------------------------

    @property
    def events(self) -> list[Event]:
        return self.motion.events

    @property
    def heel_strikes_s(self) -> dict[str, Array]:
        return self.motion.heel_strikes_s

    def ideal(self, t_s: Array) -> ImuSignals:
        """Noise-free, unquantised sensor signals and sensor poses at times `t_s` (N,)."""
        kin = kinematics(self.motion, np.asarray(t_s, dtype=np.float64))
        return sensor_signals(kin, self._segments, self._positions, self.mount_quat)

    def truth(self, t_s: Array) -> Truth:
        """The true body and sensor state at times `t_s` (N,)."""
        t = np.asarray(t_s, dtype=np.float64)
        pose = self.motion.pose(t)
        joints = self.motion.skeleton.forward_kinematics(pose.pelvis_m, pose.segment_quat)
        kin = kinematics(self.motion, t)
        signals = sensor_signals(kin, self._segments, self._positions, self.mount_quat)
        return Truth(t, pose.pelvis_m, pose.segment_quat, joints, signals.sensor_quat, signals.sensor_m)

    # --- samples -----------------------------------------------------------------------------

    def _reset(self) -> None:
        self._errors = SensorErrors(self.model, len(self.placements), self.rate_hz, self.seed)
        self._next_page = 0
        self._pages: dict[int, SampleBlock] = {}

    def _page(self, index: int) -> SampleBlock:
        if index in self._pages:
            return self._pages[index]
        if index < self._next_page:
            self._reset()
        while self._next_page <= index:
            page = self._compute_page(self._next_page)
            self._pages = {k: v for k, v in self._pages.items() if k >= self._next_page - 1}
            self._pages[self._next_page] = page
            self._next_page += 1
        return self._pages[index]

    def _compute_page(self, index: int) -> SampleBlock:
        p, s = self.page_ticks, len(self.placements)
        ticks = np.arange(index * p, (index + 1) * p)
        rng = np.random.default_rng([self.seed, 0x5A3, index])
        t_ext = np.arange(ticks[0] - 1, ticks[-1] + 2) / self.rate_hz
        ideal = self.ideal(t_ext)
        jitter = self._errors.jitter_s((p, s), rng)
        frac = (jitter * self.rate_hz)[..., None]  # (P, S, 1), |frac| <= 0.25

        def at_jitter(v: Array) -> Array:
            mid, after, before = v[1:-1], v[2:], v[:-2]
            return mid + np.where(frac >= 0, frac * (after - mid), frac * (mid - before))

        acc, gyr, mag = self._errors.apply(at_jitter(ideal.acc_m_s2), at_jitter(ideal.gyr_rad_s),
                                           at_jitter(ideal.mag_uT), rng)
        t_s = ticks / self.rate_hz
        sent = rng.random((p, s)) >= self.loss
        for d in self.dropouts:
            if d.sensor_id < s:
                sent[(t_s >= d.start_s) & (t_s < d.end_s), d.sensor_id] = False
        return SampleBlock(
            ticks=ticks, t_s=t_s, t_sample_s=t_s[:, None] + jitter,
            acc=quantise(acc, self.acc_range_g * 9.80665),
            gyr=quantise(gyr, math.radians(self.gyr_range_dps)),
            mag=quantise(mag, self.mag_range_uT),
            sent=sent,
        )

    def block(self, first_tick: int, last_tick: int) -> SampleBlock:
        """Samples for ticks first..last inclusive (first >= 0)."""
        pages = range(first_tick // self.page_ticks, last_tick // self.page_ticks + 1)
        parts = [self._page(i) for i in pages]
        start = first_tick - pages[0] * self.page_ticks
        stop = start + (last_tick - first_tick + 1)

        def cat(name: str) -> np.ndarray:
            return np.concatenate([getattr(part, name) for part in parts])[start:stop]

        return SampleBlock(*(cat(name) for name in ("ticks", "t_s", "t_sample_s", "acc", "gyr", "mag", "sent")))

    def dropped_samples(self, sensor_id: int, t_s: float) -> int:
        """Samples sensor `sensor_id` could not send in dropout windows up to time `t_s` (its STATUS count)."""
        total = 0
        for d in self.dropouts:
            if d.sensor_id == sensor_id and t_s >= d.start_s:
                first = math.ceil(d.start_s * self.rate_hz - 1e-9)
                last = math.ceil(min(d.end_s, t_s + 1e-9) * self.rate_hz - 1e-9) - 1
                total += max(0, last - first + 1)
        return total

    def in_dropout(self, sensor_id: int, t_s: float) -> bool:
        return any(d.sensor_id == sensor_id and d.start_s <= t_s < d.end_s for d in self.dropouts)
