"""Per-sensor bookkeeping from the packet stream: configuration, rate, losses, health, staleness.

Fed by the pipeline with decoded packets on the source clock; holds no I/O.
"""

from __future__ import annotations

from bisect import bisect_right
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bodypad.protocol import Decoded, Hello, ImuModel, Packet, Sample, SampleColumns, Scale, Status
from bodypad.protocol.columns import group_rows

#: Window over which the sample rate is measured, seconds of source time.
RATE_WINDOW_S = 1.0

#: Below this many samples `observe_columns` loops instead of grouping by sensor.
_LOOP_BELOW = 256
#: A sensor's arrival times beyond this many are trimmed to the rate window as they come, so the
#: table stays bounded when nothing asks for the rate (a full-speed replay without a status line).
_RECENT_MAX = 4096


@dataclass(slots=True)
class SensorState:
    """What is known about one sensor id."""

    sensor_id: int
    name: str | None = None
    hello: Hello | None = None
    scale: Scale | None = None
    status: Status | None = None
    samples: int = 0
    samples_without_hello: int = 0
    first_seen_s: float | None = None
    last_sample_s: float | None = None
    _recent_s: deque[float] = field(default_factory=deque)

    def rate_hz(self, now_s: float) -> float:
        """Samples per second over the last `RATE_WINDOW_S` of source time."""
        self._trim(now_s)
        if self.first_seen_s is None:
            return 0.0
        span = min(RATE_WINDOW_S, max(now_s - self.first_seen_s, 1e-9))
        return len(self._recent_s) / span

    def _count(self, n: int, last_s: float) -> None:
        """Account for `n` more samples whose arrival times are already in the window, the last at `last_s`."""
        self.samples += n
        self.last_sample_s = last_s
        if len(self._recent_s) > _RECENT_MAX:
            self._trim(last_s)
        if self.hello is None:
            self.samples_without_hello += n

    def _trim(self, now_s: float) -> None:
        """Forget arrival times older than the rate window before `now_s` (they arrive in order)."""
        recent = self._recent_s
        cut_s = now_s - RATE_WINDOW_S
        if len(recent) > _RECENT_MAX and recent[0] <= cut_s:  # many to forget: at once
            times = list(recent)
            self._recent_s = deque(times[bisect_right(times, cut_s):])
            return
        while recent and recent[0] <= cut_s:
            recent.popleft()

    def is_stale(self, now_s: float, stale_after_s: float) -> bool:
        """No sample for longer than `stale_after_s` (or none yet since the sensor was seen)."""
        last = self.last_sample_s if self.last_sample_s is not None else self.first_seen_s
        return last is None or now_s - last > stale_after_s


class SensorTable:
    """All sensors seen on a source, keyed by sensor id."""

    def __init__(self, names: dict[int, str] | None = None, stale_after_s: float = 0.25) -> None:
        self.names = dict(names or {})
        self.stale_after_s = stale_after_s
        self.sensors: dict[int, SensorState] = {}

    def _get(self, sensor_id: int, t_s: float) -> SensorState:
        state = self.sensors.get(sensor_id)
        if state is None:
            state = self.sensors[sensor_id] = SensorState(sensor_id, self.names.get(sensor_id), first_seen_s=t_s)
        return state

    def observe(self, packet: Packet, t_s: float) -> SensorState:
        """Account for one packet received at source time `t_s`."""
        state = self._get(packet.sensor_id, t_s)
        if isinstance(packet, Sample):
            state._recent_s.append(t_s)
            state._count(1, t_s)
        elif isinstance(packet, Hello):
            if state.hello != packet:
                state.hello = packet
                state.scale = Scale.from_hello(packet)
        elif isinstance(packet, Status):
            state.status = packet
        return state

    def observe_columns(self, samples: SampleColumns, t_s: np.ndarray | float) -> None:
        """`observe` each of `samples` in order; t_s: (N,) source times of arrival, s, or one for all.

        Other packets still go through `observe`, in stream order with these (`observe_decoded`).
        """
        n = len(samples)
        if n == 0:
            return
        times = np.broadcast_to(np.asarray(t_s, dtype=np.float64), (n,))
        if n < _LOOP_BELOW:
            get = self._get
            for sid, t in zip(samples.sensor_id.tolist(), times.tolist(), strict=True):
                state = get(sid, t)
                state._recent_s.append(t)
                state._count(1, t)
            return
        order, groups = group_rows(samples.sensor_id)
        ordered = times[order]
        for sid, start, stop in groups:  # in order of first appearance, as sensors join the table
            stamps = ordered[start:stop].tolist()
            state = self._get(sid, stamps[0])
            state._recent_s.extend(stamps)
            state._count(stop - start, stamps[-1])

    def observe_decoded(self, decoded: Decoded, t_s: float | np.ndarray,
                        others_t_s: Sequence[float] | None = None) -> None:
        """`observe` every packet of a `Framer.feed_columns` result in stream order: the samples at `t_s`
        (one time for all, or (N,) per sample), the other packets at `others_t_s` (one per entry of
        ``decoded.others``; default `t_s` when that is one time)."""
        done = 0
        samples = decoded.samples
        times = np.broadcast_to(np.asarray(t_s, dtype=np.float64), (len(samples),))
        if others_t_s is None:
            if np.ndim(t_s):
                raise ValueError("per-sample times need others_t_s for the other packets")
            others_t_s = [float(t_s)] * len(decoded.others)  # type: ignore[arg-type]
        for (before, _end, packet), t_other in zip(decoded.others, others_t_s, strict=True):
            state = self.sensors.get(packet.sensor_id)
            if before > done and (state is None or (state.hello is None and isinstance(packet, Hello))):
                # where order matters (a sensor new to the table, its first HELLO) take the samples first
                self.observe_columns(samples.take(slice(done, before)), times[done:before])
                done = before
            self.observe(packet, t_other)
        if done < len(samples):
            self.observe_columns(samples.take(slice(done, None)) if done else samples, times[done:])

    def stale(self, now_s: float) -> list[int]:
        return [sid for sid, s in sorted(self.sensors.items()) if s.is_stale(now_s, self.stale_after_s)]

    def summary(self, now_s: float, sequence: dict[int, Any]) -> list[dict[str, Any]]:
        """One dict per sensor for status lines and JSON: rate, losses, battery, staleness."""
        rows = []
        for sid, s in sorted(self.sensors.items()):
            seq = sequence.get(sid)
            status = s.status
            hello = s.hello
            rows.append({
                "sensor_id": sid,
                "name": s.name,
                "imu": _model_name(hello.imu_model) if hello else None,
                "odr_hz": hello.odr_hz if hello else None,
                "has_mag": hello.has_mag if hello else None,
                "rate_hz": round(s.rate_hz(now_s), 1),
                "samples": s.samples,
                "lost": seq.lost if seq else 0,
                "duplicates": seq.duplicates if seq else 0,
                "device_dropped": status.dropped_samples if status else None,
                "battery_pct": status.battery_pct if status and status.battery_pct != 255 else None,
                "battery_mv": status.battery_mv if status and status.battery_mv else None,
                "rssi_dbm": status.rssi_dbm if status and status.rssi_dbm != 127 else None,
                "stale": s.is_stale(now_s, self.stale_after_s),
                "configured": hello is not None,
            })
        return rows


def _model_name(model: int) -> str:
    try:
        return ImuModel(model).name
    except ValueError:
        return f"model-{model}"
