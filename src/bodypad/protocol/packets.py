"""Packet structs of the bodypad wire protocol, version 1 (spec: firmware/PROTOCOL.md).

A raw frame is ``version:u8 | type:u8 | body | crc16:u16`` with every field little-endian; the CRC
(CRC-16/CCITT-FALSE, `crc.py`) covers version, type and body. On a byte stream each raw frame is
COBS-encoded and followed by one 0x00 (`framing.py`). Packet type ids are never reused: a retired
id stays reserved forever, and a new field means a new type id.

Raw inertial values are int16 counts: ``+-32768`` corresponds to the full-scale range given in the
sensor's HELLO (`scaling.py` turns counts into m/s^2, rad/s and uT).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar

PROTOCOL_VERSION = 1

HEADER = struct.Struct("<BB")
CRC_SIZE = 2

#: The radio link (nRF24L01) carries at most this many bytes per packet, delimiter included.
RADIO_PAYLOAD_MAX = 32


class PacketType(IntEnum):
    """Packet type ids. Never renumber, never reuse: add new ids instead."""

    HELLO = 0x01
    SAMPLE = 0x10
    SAMPLE_MAG = 0x11
    STATUS = 0x20


class ImuModel(IntEnum):
    """IMU part numbers a sensor can announce in HELLO. Ids are never reused."""

    UNKNOWN = 0
    MPU6050 = 1
    MPU6500 = 2
    MPU9250 = 3
    ICM20948 = 4
    BMI160 = 5
    LSM6DSOX = 6
    ICM42688P = 7
    BMI270 = 8
    SIMULATED = 200
    IMPORTED = 201


HELLO_FLAG_HAS_MAG = 0x01


@dataclass(frozen=True, slots=True)
class Hello:
    """A sensor introduces itself and its configuration (sent on start and every few seconds)."""

    TYPE: ClassVar[PacketType] = PacketType.HELLO
    BODY: ClassVar[struct.Struct] = struct.Struct("<BBBBHHHBBBI")

    sensor_id: int
    imu_model: int
    acc_range_g: int
    gyr_range_dps: int
    mag_range_uT: int
    odr_hz: int
    firmware: tuple[int, int, int]
    uid: int
    has_mag: bool = False

    def body(self) -> bytes:
        flags = HELLO_FLAG_HAS_MAG if self.has_mag else 0
        major, minor, patch = self.firmware
        return self.BODY.pack(
            self.sensor_id, self.imu_model, self.acc_range_g, flags, self.gyr_range_dps,
            self.mag_range_uT, self.odr_hz, major, minor, patch, self.uid,
        )

    @classmethod
    def from_body(cls, body: bytes) -> Hello:
        sid, model, acc_g, flags, gyr_dps, mag_ut, odr, major, minor, patch, uid = cls.BODY.unpack(body)
        return cls(sid, model, acc_g, gyr_dps, mag_ut, odr, (major, minor, patch), uid,
                   bool(flags & HELLO_FLAG_HAS_MAG))


@dataclass(frozen=True, slots=True)
class Sample:
    """One inertial sample: raw int16 counts in the sensor frame, device time in microseconds.

    `seq` is a per-sensor uint16 counter (wraps), `t_device_us` a uint32 device clock (wraps every
    ~71.6 min). `mag_raw` is None for a 6-axis sample (type SAMPLE) and set for SAMPLE_MAG.
    """

    TYPE: ClassVar[PacketType] = PacketType.SAMPLE
    BODY: ClassVar[struct.Struct] = struct.Struct("<BHI3h3h")
    BODY_MAG: ClassVar[struct.Struct] = struct.Struct("<BHI3h3h3h")

    sensor_id: int
    seq: int
    t_device_us: int
    acc_raw: tuple[int, int, int]
    gyr_raw: tuple[int, int, int]
    mag_raw: tuple[int, int, int] | None = None

    @property
    def packet_type(self) -> PacketType:
        return PacketType.SAMPLE if self.mag_raw is None else PacketType.SAMPLE_MAG

    def body(self) -> bytes:
        if self.mag_raw is None:
            return self.BODY.pack(self.sensor_id, self.seq, self.t_device_us, *self.acc_raw, *self.gyr_raw)
        return self.BODY_MAG.pack(self.sensor_id, self.seq, self.t_device_us, *self.acc_raw,
                                  *self.gyr_raw, *self.mag_raw)

    @classmethod
    def from_body(cls, body: bytes) -> Sample:
        v = cls.BODY.unpack(body)
        return cls(v[0], v[1], v[2], v[3:6], v[6:9], None)

    @classmethod
    def from_body_mag(cls, body: bytes) -> Sample:
        v = cls.BODY_MAG.unpack(body)
        return cls(v[0], v[1], v[2], v[3:6], v[6:9], v[9:12])


BATTERY_PCT_UNKNOWN = 255
RSSI_UNKNOWN = 127
TEMPERATURE_UNKNOWN = -32768


@dataclass(frozen=True, slots=True)
class Status:
    """Health of a sensor node, sent about once a second.

    `battery_mv` 0 = unknown; `battery_pct` 255 = unknown; `rssi_dbm` 127 = unknown;
    `dropped_samples` counts samples the node could not send since boot (cumulative);
    `temperature_cdeg` is in 0.01 degC, -32768 = unknown.
    """

    TYPE: ClassVar[PacketType] = PacketType.STATUS
    BODY: ClassVar[struct.Struct] = struct.Struct("<BHBbIIh")

    sensor_id: int
    battery_mv: int
    battery_pct: int
    rssi_dbm: int
    dropped_samples: int
    uptime_ms: int
    temperature_cdeg: int = TEMPERATURE_UNKNOWN

    def body(self) -> bytes:
        return self.BODY.pack(self.sensor_id, self.battery_mv, self.battery_pct, self.rssi_dbm,
                              self.dropped_samples, self.uptime_ms, self.temperature_cdeg)

    @classmethod
    def from_body(cls, body: bytes) -> Status:
        return cls(*cls.BODY.unpack(body))


Packet = Hello | Sample | Status

#: type id -> (exact body size, body decoder); keyed by plain int so a raw byte looks it up directly.
BODY_DECODERS: dict[int, tuple[int, Callable[[bytes], Packet]]] = {
    PacketType.HELLO: (Hello.BODY.size, Hello.from_body),
    PacketType.SAMPLE: (Sample.BODY.size, Sample.from_body),
    PacketType.SAMPLE_MAG: (Sample.BODY_MAG.size, Sample.from_body_mag),
    PacketType.STATUS: (Status.BODY.size, Status.from_body),
}


def packet_type_of(packet: Packet) -> PacketType:
    """The wire type id of a packet object."""
    if isinstance(packet, Sample):
        return packet.packet_type
    return packet.TYPE


def raw_frame_size(packet_type: PacketType) -> int:
    """Size in bytes of a raw (un-stuffed) frame of this type: header + body + CRC."""
    return HEADER.size + BODY_DECODERS[packet_type][0] + CRC_SIZE
