"""CRC-16/CCITT-FALSE over each frame (poly 0x1021, init 0xFFFF, no reflection, no final xor).

Catalogue of parametrised CRC algorithms (reveng), "CRC-16/IBM-3740" a.k.a. CCITT-FALSE;
check value crc16(b"123456789") == 0x29B1. `binascii.crc_hqx` computes exactly this polynomial
without reflection, in C.
"""

import binascii

CRC16_INIT = 0xFFFF


def crc16_ccitt_false(data: bytes) -> int:
    """Return the CRC-16/CCITT-FALSE of `data` as an int in 0..0xFFFF."""
    return binascii.crc_hqx(data, CRC16_INIT)
