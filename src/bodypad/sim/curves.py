"""Smooth scalar curves the body's motions are built from: steps, bumps, quintic Hermite segments.

All are C2 (continuous position, velocity and acceleration) so the accelerometer signals derived
from them have no spurious spikes. Inputs and outputs are numpy arrays of any shape.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def smootherstep(x: ArrayLike) -> Array:
    """0 for x <= 0, 1 for x >= 1, ``6x^5 - 15x^4 + 10x^3`` between (zero 1st and 2nd derivative at the ends)."""
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    return x * x * x * (x * (6.0 * x - 15.0) + 10.0)


def smootherstep_integral(x: ArrayLike) -> Array:
    """The integral of `smootherstep` from 0 to x (x - 1/2 beyond 1, 0 below 0)."""
    x = np.asarray(x, dtype=np.float64)
    c = np.clip(x, 0.0, 1.0)
    inside = c ** 4 * (c * (c - 3.0) + 2.5)  # x^6 - 3x^5 + 2.5x^4
    return np.where(x > 1.0, 0.5 + (x - 1.0), inside)


def bump(x: ArrayLike) -> Array:
    """``64 x^3 (1-x)^3`` on [0, 1], 0 outside: peak 1 at x = 0.5, C2 at both ends."""
    x = np.asarray(x, dtype=np.float64)
    inside = (x > 0.0) & (x < 1.0)
    c = np.where(inside, x, 0.0)
    return np.where(inside, 64.0 * (c * (1.0 - c)) ** 3, 0.0)


def ramp(t: ArrayLike, start: float, duration: float) -> Array:
    """`smootherstep` from 0 at `start` to 1 at `start + duration` (a step when duration <= 0)."""
    t = np.asarray(t, dtype=np.float64)
    if duration <= 0:
        return (t >= start).astype(np.float64)
    return smootherstep((t - start) / duration)


def window(t: ArrayLike, start: float, end: float, rise: float, fall: float | None = None) -> Array:
    """Smooth 0 -> 1 -> 0: rises over [start, start+rise], falls over [end-fall, end]."""
    fall = rise if fall is None else fall
    return ramp(t, start, rise) * (1.0 - ramp(t, end - fall, fall))


def quintic_hermite(t: ArrayLike, knots_t: ArrayLike, values: ArrayLike,
                    d1: ArrayLike | None = None, d2: ArrayLike | None = None) -> Array:
    """Piecewise quintic through knots with given values, first and second derivatives (C2).

    `knots_t` increasing (s); `values`, `d1` (per s), `d2` (per s^2) one per knot (derivatives default
    to 0). Outside the knots the curve is held at the end values.
    """
    t = np.asarray(t, dtype=np.float64)
    kt = np.asarray(knots_t, dtype=np.float64)
    p = np.asarray(values, dtype=np.float64)
    v = np.zeros_like(p) if d1 is None else np.asarray(d1, dtype=np.float64)
    a = np.zeros_like(p) if d2 is None else np.asarray(d2, dtype=np.float64)
    tc = np.clip(t, kt[0], kt[-1])
    i = np.clip(np.searchsorted(kt, tc, side="right") - 1, 0, len(kt) - 2)
    h = kt[i + 1] - kt[i]
    s = (tc - kt[i]) / h
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s2
    h00 = 1 - 10 * s3 + 15 * s4 - 6 * s5
    h10 = s - 6 * s3 + 8 * s4 - 3 * s5
    h20 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5
    h01 = 10 * s3 - 15 * s4 + 6 * s5
    h11 = -4 * s3 + 7 * s4 - 3 * s5
    h21 = 0.5 * s3 - s4 + 0.5 * s5
    out = (h00 * p[i] + h10 * h * v[i] + h20 * h * h * a[i]
           + h01 * p[i + 1] + h11 * h * v[i + 1] + h21 * h * h * a[i + 1])
    # Hold beyond the ends (with the end velocity zero this is C2; knots are designed that way).
    return np.where(t < kt[0], p[0], np.where(t > kt[-1], p[-1], out))


def sway(t: ArrayLike, freqs_hz: Sequence[float], phases: ArrayLike, weights: Sequence[float]) -> Array:
    """A sum of sines normalised so that the weights sum to the peak amplitude 1."""
    t = np.asarray(t, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    out = np.zeros_like(t)
    for f, ph, wk in zip(freqs_hz, np.asarray(phases, dtype=np.float64), w, strict=True):
        out = out + wk * np.sin(2.0 * np.pi * f * t + ph)
    return out
