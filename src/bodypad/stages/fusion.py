"""The fusion stage: scaled samples per sensor into orientations (`bodypad.core.fusion`).

For each SAMPLE in a tick: counts are scaled with the sensor's HELLO full-scale ranges
(`bodypad.protocol.scaling`), the device clock is unwrapped (`protocol.timebase`) and the sample goes
to that sensor's `SensorFusion` (screening, mount, start-up bias, filter). A sample that arrives
before its sensor's HELLO cannot be scaled and is counted, not guessed at. A HELLO whose rate or
ranges change rebuilds that sensor's filter (the node restarted with another configuration).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bodypad.core.frames import Mount
from bodypad.core.fusion import DEFAULT_FILTER, SensorFusion, SensorSpec, filter_class
from bodypad.pipeline.values import Orientations, Tick, TickBlock, Vec3
from bodypad.protocol import Hello, Sample
from bodypad.protocol.columns import group_rows
from bodypad.protocol.timebase import DeviceClock


class _Sensor:
    __slots__ = ("hello", "fusion", "clock", "acc_k", "gyr_k", "mag_k")

    def __init__(self, hello: Hello, filter_name: str, mount: Mount | None) -> None:
        from bodypad.protocol import Scale

        scale = Scale.from_hello(hello)
        self.hello = hello
        self.fusion = SensorFusion(SensorSpec.from_hello(hello), filter_name, mount=mount)
        self.clock = DeviceClock()
        self.acc_k = scale.acc_m_s2_per_count
        self.gyr_k = scale.gyr_rad_s_per_count
        self.mag_k = scale.mag_uT_per_count


def _same_config(a: Hello, b: Hello) -> bool:
    return (a.odr_hz, a.acc_range_g, a.gyr_range_dps, a.mag_range_uT, a.has_mag) == \
           (b.odr_hz, b.acc_range_g, b.gyr_range_dps, b.mag_range_uT, b.has_mag)


class FusionStage:
    """Pipeline stage ``fusion``: `Tick` in, `Orientations` out (None when the tick had no sample)."""

    name = "fusion"

    def __init__(self, filter_name: str = DEFAULT_FILTER, mounts: dict[int, Mount] | None = None) -> None:
        filter_class(filter_name)  # unknown names fail here, before anything runs
        self.filter_name = filter_name
        self.mounts = dict(mounts or {})
        self._sensors: dict[int, _Sensor] = {}
        self.samples_before_hello: dict[int, int] = {}
        #: Sensor ids whose earlier samples in a tick go into `Orientations.earlier` (step detectors).
        self.earlier_for: frozenset[int] = frozenset()

    def process(self, tick: Tick) -> Orientations | None:
        updated: set[int] = set()
        acc_now: dict[int, tuple[float, float, float]] = {}
        gyr_now: dict[int, tuple[float, float, float]] = {}
        keep = self.earlier_for
        t_now: dict[int, float] = {}
        earlier: dict[int, list[tuple[float, Vec3, Vec3]]] = {}
        sensors = self._sensors
        for packet in tick.packets:
            if isinstance(packet, Sample):
                sensor = sensors.get(packet.sensor_id)
                if sensor is None:
                    self.samples_before_hello[packet.sensor_id] = self.samples_before_hello.get(packet.sensor_id, 0) + 1
                    continue
                ka, kg = sensor.acc_k, sensor.gyr_k
                ax, ay, az = packet.acc_raw
                gx, gy, gz = packet.gyr_raw
                mag_raw = packet.mag_raw
                mag = None
                if mag_raw is not None:
                    km = sensor.mag_k
                    mag = (mag_raw[0] * km, mag_raw[1] * km, mag_raw[2] * km)
                acc, gyr = (ax * ka, ay * ka, az * ka), (gx * kg, gy * kg, gz * kg)
                t_dev = sensor.clock.seconds(packet.t_device_us)
                sensor.fusion.update(t_dev, acc, gyr, mag)
                sid = packet.sensor_id
                if sid in keep and sid in t_now:
                    earlier.setdefault(sid, []).append((t_now[sid], acc_now[sid], gyr_now[sid]))
                t_now[sid] = t_dev
                updated.add(sid)
                m = sensor.fusion.mount
                acc_now[sid] = m.apply3(*acc) if m is not None else acc
                gyr_now[sid] = m.apply3(*gyr) if m is not None else gyr
            elif isinstance(packet, Hello):
                known = sensors.get(packet.sensor_id)
                if known is None or not _same_config(known.hello, packet):
                    sensors[packet.sensor_id] = _Sensor(packet, self.filter_name, self.mounts.get(packet.sensor_id))
                    # a restarted node: its new clock starts afresh, earlier samples are not timed against it
                    t_now.pop(packet.sensor_id, None)
                    earlier.pop(packet.sensor_id, None)
                else:
                    known.hello = packet
        if not updated:
            return None
        for sid, rows in earlier.items():
            rows[:] = [(t_now[sid] - t, a, g) for t, a, g in rows]
        return Orientations(tick.t_s, {sid: s.fusion.quat for sid, s in sensors.items()}, frozenset(updated),
                            acc_now, gyr_now, earlier)

    def process_block(self, block: TickBlock) -> list[Orientations | None]:
        """`process` for the consecutive ticks of a `TickBlock` (a replay at full speed): the same values,
        one per tick, from one `SensorFusion.update_many` call per sensor over all of the block's samples.

        The ticks up to the last one in which a HELLO introduces or reconfigures a sensor, or a sample
        arrives from a sensor that has not sent one, are processed tick by tick; the rest as a block."""
        sensors = self._sensors
        columns = block.decoded.samples
        order, groups = group_rows(columns.sensor_id)
        upto = self._configuring_ticks(block, order, groups)
        if upto:
            head, tail = block.split(upto)
            configuring = [self.process(t) for t in head.ticks()]
            return configuring + self.process_block(tail) if tail.t_s else configuring
        for _, _, packet in block.decoded.others:  # same configuration: only the stored HELLO changes
            if isinstance(packet, Hello):
                sensors[packet.sensor_id].hello = packet
        n_ticks = len(block.t_s)
        ticks = np.arange(n_ticks)
        before = {sid: s.fusion.quat for sid, s in sensors.items()}
        # per sensor and tick: its orientation, and (ticks it was updated in) its latest mounted sample
        quat_by: dict[int, list[np.ndarray]] = {}
        now_by: dict[int, dict[int, tuple[Vec3, Vec3]]] = {}
        earlier_by: dict[int, dict[int, list[tuple[float, Vec3, Vec3]]]] = {}
        for sid, start, stop in groups:
            sensor = sensors[sid]
            rows = order[start:stop]
            tick_of = block.sample_tick[rows]
            t_dev_s = sensor.clock.seconds_many(columns.t_device_us[rows])
            acc = columns.acc_raw[rows] * sensor.acc_k
            gyr = columns.gyr_raw[rows] * sensor.gyr_k
            mag = None
            if sensor.fusion.filter.use_mag:
                mag = np.where(columns.has_mag[rows][:, None], columns.mag_raw[rows] * sensor.mag_k, np.nan)
            quats, _ = sensor.fusion.update_many(t_dev_s, acc, gyr, mag)
            m = sensor.fusion.mount
            if m is not None:
                acc, gyr = m.apply(acc), m.apply(gyr)
            # per tick: the last of this sensor's samples up to its end (-1: none yet in this block)
            last = np.searchsorted(tick_of, ticks, side="right") - 1
            quat_by[sid] = list(np.vstack([before[sid], quats])[last + 1])  # row 0: as before the block
            updated_in = np.flatnonzero(np.bincount(tick_of, minlength=n_ticks))
            latest_rows = last[updated_in]
            now_by[sid] = dict(zip(updated_in.tolist(), zip(map(tuple, acc[latest_rows].tolist()),
                                                           map(tuple, gyr[latest_rows].tolist()), strict=True),
                                   strict=True))
            if sid in self.earlier_for:
                firsts = np.searchsorted(tick_of, ticks, side="left")
                times, acc_l, gyr_l = t_dev_s.tolist(), acc.tolist(), gyr.tolist()
                earlier_by[sid] = {
                    j: [(times[row] - times[i], tuple(acc_l[i]), tuple(gyr_l[i])) for i in range(int(firsts[j]), row)]
                    for j, row in zip(updated_in.tolist(), latest_rows.tolist(), strict=True) if firsts[j] < row}
        out: list[Orientations | None] = []
        quat_cols = [(sid, quat_by.get(sid), before[sid]) for sid in sensors]
        for j, t_s in enumerate(block.t_s):
            quat = {sid: before_q if q is None else q[j] for sid, q, before_q in quat_cols}
            now = {sid: rows[j] for sid, rows in now_by.items() if j in rows}
            if not now:
                out.append(None)
                continue
            earlier = {sid: rows[j] for sid, rows in earlier_by.items() if j in rows}
            out.append(Orientations(t_s, quat, frozenset(now), {sid: v[0] for sid, v in now.items()},
                                    {sid: v[1] for sid, v in now.items()}, earlier))
        return out

    def _configuring_ticks(self, block: TickBlock, order: np.ndarray, groups: list[tuple[int, int, int]]) -> int:
        """How many leading ticks of `block` must go tick by tick: through the last HELLO that introduces
        or reconfigures a sensor and the last sample of a sensor that sends no HELLO in the block."""
        upto = 0
        latest = {sid: s.hello for sid, s in self._sensors.items()}
        for (_, _, packet), j in zip(block.decoded.others, block.other_tick, strict=True):
            if isinstance(packet, Hello):
                known = latest.get(packet.sensor_id)
                if known is None or not _same_config(known, packet):
                    upto = j + 1
                latest[packet.sensor_id] = packet
        for sid, _, stop in groups:
            if sid not in latest:  # samples before any HELLO: counted tick by tick
                upto = max(upto, int(block.sample_tick[order[stop - 1]]) + 1)
        return upto

    def close(self) -> None:
        """Nothing held: orientations are values."""

    def status(self) -> dict[str, Any]:
        """Per sensor: phase, one-line message, counters (for the status line and the summary)."""
        out: dict[str, Any] = {"filter": self.filter_name, "sensors": {}}
        for sid, sensor in sorted(self._sensors.items()):
            st = sensor.fusion.status
            out["sensors"][str(sid)] = {"phase": str(st.phase), "ok": st.ok, "message": st.message,
                                        "flags": sorted(st.flags), "counters": dict(st.counters)}
        if self.samples_before_hello:
            out["samples_before_hello"] = {str(k): v for k, v in sorted(self.samples_before_hello.items())}
        return out
