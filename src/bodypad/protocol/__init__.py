"""The wire protocol, pure Python: packet structs, CRC, COBS framing, a streaming framer, and numpy
columns for decoding many samples at once (`columns.py`, `Framer.feed_columns`).

No I/O here; the same bytes are produced by the firmware's C core (firmware/common/).
Spec: firmware/PROTOCOL.md.
"""

from bodypad.protocol.columns import Decoded, SampleColumns
from bodypad.protocol.framer import Framer, FramerStats
from bodypad.protocol.framing import encode_packet, encode_raw_frame
from bodypad.protocol.packets import (
    PROTOCOL_VERSION,
    Hello,
    ImuModel,
    Packet,
    PacketType,
    Sample,
    Status,
)
from bodypad.protocol.scaling import Scale

__all__ = [
    "PROTOCOL_VERSION", "Decoded", "Framer", "FramerStats", "Hello", "ImuModel", "Packet", "PacketType",
    "Sample", "SampleColumns", "Scale", "Status", "encode_packet", "encode_raw_frame",
]
