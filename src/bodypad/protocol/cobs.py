"""Consistent Overhead Byte Stuffing (COBS).

Cheshire & Baker, "Consistent Overhead Byte Stuffing", IEEE/ACM Trans. Networking 7(2), 1999,
doi:10.1109/90.769765. An encoded frame contains no 0x00 byte, so 0x00 delimits frames on a byte
stream and a reader resynchronises at the next 0x00 after any corruption. For a frame shorter than
254 bytes the encoded form is exactly one byte longer than the raw one.
"""


class CobsError(ValueError):
    """The bytes are not a valid COBS encoding."""


def cobs_encode(raw: bytes) -> bytes:
    """Encode `raw` (may contain 0x00) into a COBS block without the trailing delimiter.

    A run of 254 non-zero bytes ending the frame is not followed by an empty 0x01 block (the
    usual convention, as in Cheshire & Baker's reference encoder).
    """
    out = bytearray()
    runs = raw.split(b"\x00")
    last_index = len(runs) - 1
    for index, run in enumerate(runs):
        while len(run) >= 254:
            out.append(0xFF)
            out += run[:254]
            run = run[254:]
            if not run and index == last_index:
                return bytes(out)
        out.append(len(run) + 1)
        out += run
    return bytes(out)


def cobs_decode(encoded: bytes) -> bytes:
    """Decode one COBS block (no 0x00 inside, no delimiter); raise `CobsError` when malformed."""
    out = bytearray()
    i = 0
    n = len(encoded)
    while i < n:
        code = encoded[i]
        if code == 0:
            raise CobsError("0x00 inside a COBS block")
        end = i + code
        if end > n:
            raise CobsError("COBS code runs past the end of the block")
        out += encoded[i + 1 : end]
        i = end
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)
