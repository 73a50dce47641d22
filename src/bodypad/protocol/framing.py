"""Frames on a byte stream: raw frame = header + body + CRC16, sent as COBS(raw) + 0x00.

Spec: firmware/PROTOCOL.md. `encode_packet` builds the bytes a sensor sends; `decode_raw_frame`
checks one un-stuffed frame and returns its packet or the reason it was rejected.
"""

from __future__ import annotations

from bodypad.protocol.cobs import CobsError, cobs_decode, cobs_encode
from bodypad.protocol.crc import crc16_ccitt_false
from bodypad.protocol.packets import (
    BODY_DECODERS,
    CRC_SIZE,
    HEADER,
    PROTOCOL_VERSION,
    Packet,
    packet_type_of,
)

DELIMITER = b"\x00"

#: Longest encoded frame (COBS, without delimiter) a reader accepts; longer runs are garbage.
MAX_ENCODED_FRAME = 255


def encode_raw_frame(packet: Packet, version: int = PROTOCOL_VERSION) -> bytes:
    """Header + body + CRC16 (little-endian), before byte stuffing."""
    head_body = HEADER.pack(version, packet_type_of(packet)) + packet.body()
    return head_body + crc16_ccitt_false(head_body).to_bytes(2, "little")


def encode_packet(packet: Packet) -> bytes:
    """The bytes a sender writes for one packet: COBS(raw frame) followed by the 0x00 delimiter."""
    return cobs_encode(encode_raw_frame(packet)) + DELIMITER


# Rejection reasons, also the names of the framer's counters.
REJECT_COBS = "cobs_errors"
REJECT_SHORT = "length_errors"
REJECT_CRC = "crc_errors"
REJECT_VERSION = "version_errors"
REJECT_UNKNOWN_TYPE = "unknown_types"
REJECT_LENGTH = "length_errors"


def decode_raw_frame(raw: bytes) -> Packet | str:
    """Decode one un-stuffed frame. Returns the packet, or the rejection reason (a counter name).

    Order of checks: length, CRC, version, known type, exact body length. A frame with a good CRC
    and an unknown type id is counted as unknown (a newer sender), not as corrupt.
    """
    if len(raw) < HEADER.size + CRC_SIZE:
        return REJECT_SHORT
    if crc16_ccitt_false(raw[:-CRC_SIZE]) != int.from_bytes(raw[-CRC_SIZE:], "little"):
        return REJECT_CRC
    version = raw[0]
    if version != PROTOCOL_VERSION:
        return REJECT_VERSION
    entry = BODY_DECODERS.get(raw[1])
    if entry is None:
        return REJECT_UNKNOWN_TYPE
    size, decoder = entry
    body = raw[HEADER.size : -CRC_SIZE]
    if len(body) != size:
        return REJECT_LENGTH
    return decoder(body)


def decode_encoded_frame(encoded: bytes) -> Packet | str:
    """Decode one COBS block (delimiter removed). Returns the packet or the rejection reason."""
    try:
        raw = cobs_decode(encoded)
    except CobsError:
        return REJECT_COBS
    return decode_raw_frame(raw)
