"""Raw int16 counts to physical units, from the full-scale ranges a sensor announces in HELLO.

Counts are symmetric: +-32768 counts = +-full scale (PROTOCOL.md, "Scaling"). Standard gravity
g0 = 9.80665 m/s^2 (CGPM 1901).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from bodypad.protocol.packets import Hello

STANDARD_GRAVITY_M_S2 = 9.80665
COUNTS_FULL_SCALE = 32768.0


@dataclass(frozen=True, slots=True)
class Scale:
    """Multipliers from counts to SI-ish units for one sensor."""

    acc_m_s2_per_count: float
    gyr_rad_s_per_count: float
    mag_uT_per_count: float

    @classmethod
    def from_hello(cls, hello: Hello) -> Scale:
        return cls(
            acc_m_s2_per_count=hello.acc_range_g * STANDARD_GRAVITY_M_S2 / COUNTS_FULL_SCALE,
            gyr_rad_s_per_count=math.radians(hello.gyr_range_dps) / COUNTS_FULL_SCALE,
            mag_uT_per_count=hello.mag_range_uT / COUNTS_FULL_SCALE,
        )


def counts_for(value: float, full_scale: float) -> int:
    """Quantise a physical value to int16 counts at `full_scale` (same units), clipping at the ends."""
    counts = round(value / full_scale * COUNTS_FULL_SCALE)
    return max(-32768, min(32767, counts))
