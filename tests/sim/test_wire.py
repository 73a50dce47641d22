"""The simulator's block framing is byte-identical to the protocol's encode_packet."""

import numpy as np

from bodypad.protocol import Framer, Sample, encode_packet
from bodypad.sim.wire import sample_frames


def test_block_frames_equal_encode_packet_byte_for_byte():
    rng = np.random.default_rng(5)
    n = 2000
    sensor = rng.integers(0, 255, n)
    seq = rng.integers(0, 1 << 17, n)  # wraps at 2^16 like the wire
    t_us = rng.integers(0, 1 << 34, n)  # wraps at 2^32
    acc, gyr, mag = (rng.integers(-32768, 32768, (n, 3)) for _ in range(3))
    acc[::3] = 0  # plenty of zero bytes for COBS
    gyr[::4] = [256, 0, -256]
    for m in (None, mag):
        frames = sample_frames(sensor, seq, t_us, acc, gyr, m)
        for i in range(n):
            packet = Sample(int(sensor[i]), int(seq[i]) & 0xFFFF, int(t_us[i]) & 0xFFFFFFFF, tuple(map(int, acc[i])),
                            tuple(map(int, gyr[i])), None if m is None else tuple(map(int, m[i])))
            assert frames[i].tobytes() == encode_packet(packet)
        framer = Framer()
        assert len(framer.feed(frames.tobytes())) == n and framer.stats.frames_bad == 0
