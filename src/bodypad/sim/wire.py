"""SAMPLE / SAMPLE_MAG frames for many samples at once, byte-identical to `bodypad.protocol.encode_packet`.

The simulator sends thousands of frames per simulated second; building each through `Sample` and
`encode_packet` costs more than simulating the body. Here the same bytes are built with numpy for a
whole block: the packed little-endian raw frame (version, type, body), CRC-16/CCITT-FALSE by the
usual byte-wise table (poly 0x1021, init 0xFFFF), then COBS (Cheshire & Baker 1999) — a SAMPLE frame is
shorter than 254 bytes, so every zero byte is simply replaced by the distance to the next one, with
one code byte in front — and the 0x00 delimiter. tests/sim/test_wire.py checks it against
`encode_packet` byte for byte.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bodypad.protocol.packets import PROTOCOL_VERSION, PacketType


def _crc_table() -> NDArray[np.uint16]:
    table = np.zeros(256, dtype=np.uint16)
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
        table[byte] = crc & 0xFFFF
    return table


_CRC_TABLE = _crc_table()


def _dtype(mag: bool) -> np.dtype:
    fields = [("version", "u1"), ("type", "u1"), ("sensor", "u1"), ("seq", "<u2"), ("t_us", "<u4"),
              ("acc", "<i2", (3,)), ("gyr", "<i2", (3,))]
    if mag:
        fields.append(("mag", "<i2", (3,)))
    return np.dtype(fields)


def crc16(raw: NDArray[np.uint8]) -> NDArray[np.uint16]:
    """CRC-16/CCITT-FALSE of each row of `raw` (M, L) uint8."""
    crc = np.full(raw.shape[0], 0xFFFF, dtype=np.uint16)
    for column in range(raw.shape[1]):
        index = ((crc >> 8) ^ raw[:, column]).astype(np.uint8)
        crc = ((crc << 8) & 0xFFFF).astype(np.uint16) ^ _CRC_TABLE[index]
    return crc


def cobs_short(raw: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """COBS of each row of `raw` (M, L), L < 254, followed by the 0x00 delimiter: (M, L + 2)."""
    m, length = raw.shape
    ext = np.concatenate([np.zeros((m, 1), dtype=np.uint8), raw], axis=1)  # a virtual zero in front
    nxt = np.full(m, length + 1, dtype=np.int64)
    out = np.empty((m, length + 2), dtype=np.uint8)
    out[:, -1] = 0
    for j in range(length, -1, -1):
        zero = ext[:, j] == 0
        out[:, j] = np.where(zero, nxt - j, ext[:, j])
        nxt = np.where(zero, j, nxt)
    return out


def sample_frames(sensor: NDArray, seq: NDArray, t_us: NDArray, acc: NDArray, gyr: NDArray,
                  mag: NDArray | None = None) -> NDArray[np.uint8]:
    """Encoded frames (COBS + delimiter), one row per sample.

    All inputs share a leading shape (...); acc, gyr, mag have a trailing 3 (int16 counts); seq is
    taken modulo 2^16 and t_us modulo 2^32 as the wire does. Returns (..., frame length) uint8.
    """
    lead = np.shape(seq)
    dtype = _dtype(mag is not None)
    raw = np.zeros(int(np.prod(lead, dtype=np.int64)), dtype=dtype)
    raw["version"] = PROTOCOL_VERSION
    raw["type"] = PacketType.SAMPLE if mag is None else PacketType.SAMPLE_MAG
    raw["sensor"] = np.broadcast_to(sensor, lead).reshape(-1)
    raw["seq"] = (np.asarray(seq).reshape(-1) & 0xFFFF).astype(np.uint16)
    raw["t_us"] = (np.asarray(t_us, dtype=np.int64).reshape(-1) & 0xFFFFFFFF).astype(np.uint32)
    raw["acc"] = np.asarray(acc).reshape(-1, 3)
    raw["gyr"] = np.asarray(gyr).reshape(-1, 3)
    if mag is not None:
        raw["mag"] = np.asarray(mag).reshape(-1, 3)
    body = raw.view(np.uint8).reshape(len(raw), dtype.itemsize)
    crc = crc16(body)
    framed = np.concatenate([body, (crc & 0xFF).astype(np.uint8)[:, None], (crc >> 8).astype(np.uint8)[:, None]],
                            axis=1)
    encoded = cobs_short(framed)
    return encoded.reshape(*lead, encoded.shape[1])
