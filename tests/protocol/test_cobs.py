"""COBS against a slow, literal reference written from the paper's description."""

from hypothesis import given
from hypothesis import strategies as st

from bodypad.protocol.cobs import CobsError, cobs_decode, cobs_encode


def reference_encode(raw: bytes) -> bytes:
    """Byte-at-a-time encoder after Cheshire & Baker (1999). For frames of 254 bytes or more it ends
    with an extra empty block where `cobs_encode` does not; the round trip covers those lengths."""
    out = bytearray([0])
    code_index, code = 0, 1
    for byte in raw:
        if byte == 0:
            out[code_index] = code
            code_index, code = len(out), 1
            out.append(0)
        else:
            out.append(byte)
            code += 1
            if code == 0xFF:
                out[code_index] = code
                code_index, code = len(out), 1
                out.append(0)
    out[code_index] = code
    return bytes(out)


@given(st.binary(max_size=700))
def test_round_trip_and_no_zero(raw):
    encoded = cobs_encode(raw)
    assert 0 not in encoded
    assert cobs_decode(encoded) == raw


@given(st.binary(max_size=253))
def test_matches_reference_and_adds_one_byte_for_short_frames(raw):
    encoded = cobs_encode(raw)
    assert encoded == reference_encode(raw)
    assert len(encoded) == len(raw) + 1


def test_known_encodings():
    # Examples from the COBS literature.
    assert cobs_encode(b"") == b"\x01"
    assert cobs_encode(b"\x00") == b"\x01\x01"
    assert cobs_encode(b"\x00\x00") == b"\x01\x01\x01"
    assert cobs_encode(b"\x11\x22\x00\x33") == b"\x03\x11\x22\x02\x33"
    assert cobs_encode(b"\x11\x00\x00\x00") == b"\x02\x11\x01\x01\x01"
    run = bytes(range(1, 255))  # 254 non-zero bytes
    assert cobs_encode(run) == b"\xff" + run
    assert cobs_encode(b"\x00" + run) == b"\x01\xff" + run


@given(st.binary(min_size=1, max_size=60))
def test_decoder_rejects_or_returns_bytes_never_crashes(data):
    try:
        assert isinstance(cobs_decode(data), bytes)
    except CobsError:
        pass
