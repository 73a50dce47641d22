"""sim:// sources read to their end: chunks, a session file, per-sensor arrays in SI units; the datasets folder."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from bodypad.errors import EndOfStream
from bodypad.protocol import Framer, Hello, Sample, Scale, Status
from bodypad.transports import open_source

CHECKOUT = Path(__file__).resolve().parents[2]


def data_dir() -> Path:
    """The datasets folder: $BODYPAD_DATA, else shared/datasets beside the checkout."""
    return Path(os.environ.get("BODYPAD_DATA", CHECKOUT.parent / "shared" / "datasets"))


def drain(url: str):
    """(source, chunks) after reading a finite sim:// URL to its end."""
    source = open_source(url)
    source.open()
    chunks = []
    try:
        while True:
            chunks += source.read(0.1)
    except EndOfStream:
        pass
    source.close()
    return source, chunks


def record(url: str, path: Path) -> Path:
    """Drain the finite sim:// URL `url` into the session file `path` (with its sensor names); returns `path`."""
    from bodypad.files.session import SessionWriter

    source, chunks = drain(url)
    with SessionWriter(path, {"sensor_names": {str(k): v for k, v in source.sensor_names.items()}}) as writer:
        for chunk in chunks:
            writer.write_chunk(chunk)
    return path


def decode(url: str):
    """(source, per-sensor dict) with physical units from the HELLO scales.

    Each sensor: seq (N,), t_us (N,), acc_m_s2, gyr_rad_s (N, 3), and its hellos/statuses.
    """
    source, chunks = drain(url)
    framer = Framer()
    packets = [p for c in chunks for p in framer.feed(c.data)]
    assert framer.stats.frames_bad == 0
    out = {}
    for sid in source.sensor_names:
        hellos = [p for p in packets if isinstance(p, Hello) and p.sensor_id == sid]
        samples = [p for p in packets if isinstance(p, Sample) and p.sensor_id == sid]
        scale = Scale.from_hello(hellos[0])
        out[sid] = {
            "hellos": hellos,
            "statuses": [p for p in packets if isinstance(p, Status) and p.sensor_id == sid],
            "seq": np.array([p.seq for p in samples]),
            "t_us": np.array([p.t_device_us for p in samples]),
            "acc_counts": np.array([p.acc_raw for p in samples]),
            "gyr_counts": np.array([p.gyr_raw for p in samples]),
            "acc_m_s2": np.array([p.acc_raw for p in samples]) * scale.acc_m_s2_per_count,
            "gyr_rad_s": np.array([p.gyr_raw for p in samples]) * scale.gyr_rad_s_per_count,
        }
    return source, out
