"""Golden vectors: the documented field values, the raw frame and the wire bytes agree."""

import struct

import pytest

from bodypad.protocol import Framer, encode_packet, encode_raw_frame
from bodypad.protocol.cobs import cobs_decode
from bodypad.protocol.crc import crc16_ccitt_false
from bodypad.protocol.framing import decode_encoded_frame
from bodypad.protocol.packets import RADIO_PAYLOAD_MAX, PacketType, raw_frame_size
from tests.support.vectors import bad_frames, golden_frames, packet_from_fields

GOLDEN = golden_frames()


def test_vector_files_cover_every_packet_type():
    assert {v.type_name for v in GOLDEN} == {t.name for t in PacketType}
    assert len(bad_frames()) >= 6


def test_crc_check_value():
    # The catalogue check value of CRC-16/CCITT-FALSE.
    assert crc16_ccitt_false(b"123456789") == 0x29B1


@pytest.mark.parametrize("vector", GOLDEN, ids=lambda v: v.name)
def test_golden_wire_decodes_to_documented_fields(vector):
    packets = Framer().feed(vector.wire)
    assert packets == [packet_from_fields(vector)]


@pytest.mark.parametrize("vector", GOLDEN, ids=lambda v: v.name)
def test_golden_fields_encode_to_wire_bytes(vector):
    packet = packet_from_fields(vector)
    assert encode_raw_frame(packet) == vector.raw
    assert encode_packet(packet) == vector.wire
    assert cobs_decode(vector.wire[:-1]) == vector.raw


@pytest.mark.parametrize("vector", GOLDEN, ids=lambda v: v.name)
def test_golden_raw_layout_is_little_endian_with_trailing_crc(vector):
    raw = vector.raw
    assert raw[0] == 1
    assert raw[1] == PacketType[vector.type_name]
    assert len(raw) == raw_frame_size(PacketType[vector.type_name])
    assert struct.unpack("<H", raw[-2:])[0] == crc16_ccitt_false(raw[:-2])
    sid = int(vector.fields["sensor_id"])
    assert raw[2] == sid
    if vector.type_name.startswith("SAMPLE"):
        assert struct.unpack_from("<H", raw, 3)[0] == int(vector.fields["seq"])
        assert struct.unpack_from("<I", raw, 5)[0] == int(vector.fields["t_device_us"])
        acc = tuple(int(v) for v in vector.fields["acc"].split(","))
        assert struct.unpack_from("<3h", raw, 9) == acc


@pytest.mark.parametrize("vector", GOLDEN, ids=lambda v: v.name)
def test_every_frame_fits_one_radio_packet(vector):
    assert 0 not in vector.wire[:-1]
    assert vector.wire[-1] == 0
    assert len(vector.wire) <= RADIO_PAYLOAD_MAX
    assert len(vector.wire) == len(vector.raw) + 2


@pytest.mark.parametrize("name,counter,wire", bad_frames(), ids=lambda v: v if isinstance(v, str) else "")
def test_bad_frames_are_rejected_and_counted(name, counter, wire):
    framer = Framer()
    assert framer.feed(wire) == []
    counts = framer.stats.as_dict()
    assert counts[counter] == 1, (name, counts)
    assert counts["frames_ok"] == 0
    assert decode_encoded_frame(wire[:-1]) == counter
