"""Response curves for analog rules: deadzone, gain, expo, clamp, invert, rate limit.

Each step is a pure function of plain floats (the rate limiter is a small object whose only state
is the last output; time enters as an argument, never from a clock). `AnalogCurve` composes the
steps in the one order the profile format documents (docs/profiles.md, "Analog rules")::

    x = value - center                   feature units (deg, m, ...)
    x = -x               if invert
    x = deadzone(x, d)                   0 inside ±d, shifted by d outside: continuous at ±d
    y = gain(x, g)                       output units: px/s for the mouse, axis fraction for a gamepad
    y = expo(y, e, lo, hi)               softer near 0, same value at 0 and at the clamp limits
    y = clamp(y, lo, hi)
    y = RateLimiter(r)(y, dt_s)          at most r output units per second (per tick: r·dt)

The expo shape is the cubic used by radio-control transmitters, ``f(u) = (1 - e)·u + e·u³`` on the
input normalised to the clamp limit, u ∈ [-1, 1] (e = 0 is linear, e = 1 the full cubic); it keeps
f(0) = 0, f(±1) = ±1 and is monotonic for 0 ≤ e ≤ 1. Beyond ±1 it continues along its end tangent,
so it stays monotonic and the clamp that follows decides the limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def deadzone(x: float, width: float) -> float:
    """0 for |x| ≤ width, else x moved towards 0 by `width` (so the output starts at 0, no jump).

    `width` is in the units of `x` and must be ≥ 0.
    """
    if width < 0:
        raise ValueError(f"deadzone width must be >= 0, not {width}")
    if x > width:
        return x - width
    if x < -width:
        return x + width
    return 0.0


def gain(x: float, factor: float) -> float:
    """`x` scaled by `factor` (output units per input unit, e.g. px/s per degree)."""
    return x * factor


def invert(x: float) -> float:
    """`x` with its sign flipped (a lean right that should move left)."""
    return -x


def clamp(x: float, lo: float, hi: float) -> float:
    """`x` limited to [lo, hi]; NaN counts as 0 (no data is no motion), then limited like any value."""
    if lo > hi:
        raise ValueError(f"clamp needs lo <= hi, not [{lo}, {hi}]")
    if math.isnan(x):
        x = 0.0
    return _limit(x, lo, hi)


def _limit(x: float, lo: float, hi: float) -> float:
    """``min(max(x, lo), hi)``, the same comparisons without the builtins' call overhead (curves run every tick)."""
    x = lo if lo > x else x
    return hi if hi < x else x


def expo(x: float, amount: float, lo: float = -1.0, hi: float = 1.0) -> float:
    """The cubic expo curve on `x` normalised to its limit: ``limit·((1-e)·u + e·u³)``, u = x/limit.

    The limit is `hi` for positive x and ``-lo`` for negative x (both must be > 0 on the side they
    serve, or x passes through unchanged). `amount` e is in [0, 1]. Beyond the limit the curve goes on
    along its tangent at u = ±1 (slope 1 + 2e), so it is continuous and monotonic everywhere.
    """
    if not 0.0 <= amount <= 1.0:
        raise ValueError(f"expo must be within [0, 1], not {amount}")
    limit = hi if x >= 0 else -lo
    if not limit > 0 or math.isinf(limit) or amount == 0.0:
        return x
    u = x / limit
    if abs(u) <= 1.0:
        shaped = (1.0 - amount) * u + amount * u * u * u
    else:
        sign = 1.0 if u > 0 else -1.0
        shaped = sign * (1.0 + (1.0 + 2.0 * amount) * (abs(u) - 1.0))
    return limit * shaped


class RateLimiter:
    """Limits how fast a value may change: at most `max_rate_per_s` output units per second.

    ``limiter(value, dt_s)`` returns the value moved from the previous output towards `value` by no
    more than ``max_rate_per_s · dt_s``. The first call (and the first after `reset()`) passes the value
    through unchanged unless `reset(start)` gave a starting point. No clock is read: `dt_s` is given.
    """

    def __init__(self, max_rate_per_s: float) -> None:
        if not max_rate_per_s > 0:
            raise ValueError(f"rate limit must be > 0 units per second, not {max_rate_per_s}")
        self.max_rate_per_s = float(max_rate_per_s)
        self.last: float | None = None

    def __call__(self, value: float, dt_s: float) -> float:
        if self.last is None:
            self.last = value
            return value
        step = self.max_rate_per_s * (0.0 if 0.0 > dt_s else dt_s)  # max(dt_s, 0.0)
        self.last = _limit(value, self.last - step, self.last + step)
        return self.last

    def reset(self, start: float | None = None) -> None:
        """Forget the previous output; with `start`, the next output moves from `start`."""
        self.last = start


@dataclass(frozen=True, slots=True)
class AnalogCurve:
    """The static part of an analog rule's mapping (everything but the rate limit), as one callable.

    Units: `center` and `deadzone` in the feature's units; `gain` in output units per feature unit;
    `lo`/`hi` (the clamp) and the result in output units. ``curve(value) -> output``.
    """

    gain: float
    center: float = 0.0
    deadzone: float = 0.0
    expo: float = 0.0
    lo: float = -math.inf
    hi: float = math.inf
    invert: bool = False

    def __call__(self, value: float) -> float:
        lo, hi = self.lo, self.hi
        if math.isnan(value):
            return clamp(0.0, lo, hi)
        width, amount = self.deadzone, self.expo
        if width < 0 or not 0.0 <= amount <= 1.0 or lo > hi:
            return self._steps(value)  # raises the step's ValueError
        # The steps of `_steps`, written out (an analog rule runs this every tick): the same operations.
        x = value - self.center
        if self.invert:
            x = -x
        if x > width:
            x = x - width
        elif x < -width:
            x = x + width
        else:
            x = 0.0
        y = x * self.gain
        if amount != 0.0:
            y = expo(y, amount, lo, hi)
        if math.isnan(y):
            y = 0.0
        return _limit(y, lo, hi)

    def _steps(self, value: float) -> float:
        """The curve as the composition of the step functions, in the documented order (module docstring)."""
        x = value - self.center
        if self.invert:
            x = invert(x)
        y = gain(deadzone(x, self.deadzone), self.gain)
        y = expo(y, self.expo, self.lo, self.hi)
        return clamp(y, self.lo, self.hi)

    def full_scale_input(self) -> tuple[float, float]:
        """Distances from `center` (feature units) at which the output reaches `lo` and `hi` without expo.

        Infinite when that side is unclamped or the gain is 0; useful for documenting a profile.
        """
        if self.gain == 0:
            return (math.inf, math.inf)
        return (self.deadzone + abs(self.lo / self.gain), self.deadzone + abs(self.hi / self.gain))
