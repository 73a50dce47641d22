"""Unwrapping a sensor's 32-bit microsecond clock into seconds (PROTOCOL.md section 7).

`t_device_us` wraps every 2^32 us (about 71.6 min). A backward step of more than half the range is
a wrap; a smaller backward step is a real jump (reordered or rebooted) and is passed on as is, for
the fusion front-end's timestamp screening to judge.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

_WRAP_US = 1 << 32
_HALF_US = _WRAP_US // 2


class DeviceClock:
    """Turns successive raw `t_device_us` values of one sensor into monotonic seconds."""

    __slots__ = ("_last_us", "_offset_us")

    def __init__(self) -> None:
        self._last_us: int | None = None
        self._offset_us = 0

    def seconds(self, t_device_us: int) -> float:
        """Unwrapped device time of this sample, seconds since the sensor's clock started."""
        last = self._last_us
        if last is not None and last - t_device_us > _HALF_US:
            self._offset_us += _WRAP_US
        self._last_us = t_device_us
        return (t_device_us + self._offset_us) * 1e-6

    def seconds_many(self, t_device_us: NDArray[np.int64]) -> NDArray[np.float64]:
        """`seconds` over (N,) successive raw values at once: (N,) seconds, the same numbers."""
        us = np.asarray(t_device_us, dtype=np.int64)
        if us.shape[0] == 0:
            return np.empty(0)
        last = self._last_us
        prev = np.empty_like(us)
        prev[1:] = us[:-1]
        prev[0] = us[0] if last is None else last
        offset = self._offset_us + _WRAP_US * np.cumsum(prev - us > _HALF_US)
        self._offset_us = int(offset[-1])
        self._last_us = int(us[-1])
        return (us + offset) * 1e-6

    def reset(self) -> None:
        """The sensor restarted (a new HELLO): its clock may begin again at zero."""
        self._last_us = None
        self._offset_us = 0
