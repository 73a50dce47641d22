"""The one small interface every orientation filter implements.

A filter turns one sensor's accelerometer (m/s²), gyroscope (rad/s) and, optionally, magnetometer (µT)
samples into the orientation of the sensor: a unit quaternion ``(w, x, y, z)`` from sensor to world
(z-up world, `bodypad.core.frames`), ``v_world = q ⊗ v_sensor ⊗ q*``.

Each filter keeps three things apart:

- ``params``: a frozen dataclass of user-facing settings, with units in the field names and defaults;
- ``coeffs``: coefficients derived once from the params and the sampling period (read-only);
- the state: everything that changes per sample, read with `get_state` and restored with `set_state`
  (a plain dict; restoring a snapshot and feeding the same samples gives identical output).

Filters are fed clean samples. Screening for NaN, saturation, stuck sensors, bad timestamps and gaps is
the job of the per-sensor front-end `bodypad.core.fusion.sensor.SensorFusion`, which calls `update`
with ``acc_m_s2=None`` (a gyroscope-only step) when the accelerometer sample must not be used.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.errors import BodypadError

Vec3 = Sequence[float] | NDArray[np.float64]


class FusionConfigError(BodypadError):
    """A fusion configuration that cannot work: unknown filter name, unknown or invalid parameter."""


class OrientationFilter(ABC):
    """Base of the orientation filters. Subclasses set `name`, `Params`, `supports_mag`, `estimates_bias`.

    Construct with the nominal sampling rate (Hz), whether to use the magnetometer (9D) and optional
    params; `update` once per sample, or `update_batch` on (N, 3) arrays. `quat` is the current
    sensor-to-world orientation (4,). Without a magnetometer the heading is relative: it starts at zero
    and follows gyroscope integration (it cannot be observed from gravity alone).
    """

    name: ClassVar[str]
    Params: ClassVar[type]
    #: True when the filter can use a magnetometer for absolute heading (9D).
    supports_mag: ClassVar[bool] = False
    #: True when the filter estimates the gyroscope bias itself while running.
    estimates_bias: ClassVar[bool] = False
    #: One line for `bodypad` listings: what the filter is and where it comes from.
    summary: ClassVar[str] = ""

    def __init__(self, rate_hz: float, *, use_mag: bool = False, params: Any = None) -> None:
        if not (isinstance(rate_hz, int | float) and math.isfinite(rate_hz) and rate_hz > 0):
            raise FusionConfigError(f"{self.name}: rate_hz must be a positive number of Hz, got {rate_hz!r}")
        if use_mag and not self.supports_mag:
            raise FusionConfigError(
                f"{self.name}: this filter does not use a magnetometer (pick 'vqf' for 9D fusion)"
            )
        self.rate_hz = float(rate_hz)
        self.dt_s = 1.0 / self.rate_hz
        self.use_mag = bool(use_mag)
        if params is None:
            params = self.Params()
        elif isinstance(params, Mapping):
            params = params_from_mapping(self.Params, params, self.name)
        elif not isinstance(params, self.Params):
            raise FusionConfigError(f"{self.name}: params must be a {self.Params.__name__} or a mapping")
        self.params = params
        self.coeffs = self._derive(params)
        self.reset()

    # -- what each filter provides ------------------------------------------------------------------------
    @abstractmethod
    def _derive(self, params: Any) -> Any:
        """Coefficients derived from ``params`` and ``self.dt_s`` (read-only afterwards)."""

    @abstractmethod
    def reset(self) -> None:
        """Back to the state of a freshly constructed filter (params and coeffs kept)."""

    @abstractmethod
    def update(
        self,
        acc_m_s2: Vec3 | None,
        gyr_rad_s: Vec3,
        mag_uT: Vec3 | None = None,
        dt_s: float | None = None,
    ) -> None:
        """Process one sample: acc (3,) m/s² or None (gyro-only step), gyr (3,) rad/s, mag (3,) µT or None.

        ``dt_s`` is the time since the previous sample (default: the nominal ``1 / rate_hz``).
        """

    @property
    @abstractmethod
    def quat(self) -> NDArray[np.float64]:
        """Current sensor-to-world orientation, (4,) unit quaternion (w, x, y, z); a fresh array."""

    @abstractmethod
    def get_state(self) -> dict[str, Any]:
        """A snapshot of the full state (a deep copy; plain floats, lists and arrays)."""

    @abstractmethod
    def set_state(self, state: Mapping[str, Any]) -> None:
        """Restore a snapshot taken with `get_state` from a filter with the same params and rate."""

    # -- optional hooks with sensible defaults ----------------------------------------------------------
    def seed_gyro_bias(self, bias_rad_s: ArrayLike, sigma_rad_s: float) -> None:
        """Start from a gyroscope bias measured elsewhere (the start-up still period), (3,) rad/s."""
        raise NotImplementedError

    @property
    def bias_rad_s(self) -> NDArray[np.float64]:
        """The gyroscope bias currently subtracted, (3,) rad/s."""
        return np.zeros(3)

    @property
    def rest_detected(self) -> bool | None:
        """True/False when the filter detects rest itself, None when it does not."""
        return None

    def update_batch(
        self,
        acc_m_s2: ArrayLike,
        gyr_rad_s: ArrayLike,
        mag_uT: ArrayLike | None = None,
        dt_s: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """Process (N, 3) arrays in order; returns the orientation after each sample, (N, 4).

        Identical to calling `update` on each row (``dt_s``: None for the nominal period, or (N,) s).
        Subclasses may override with a faster path that gives the same numbers.
        """
        acc, gyr, mag, dts = _batch_inputs(acc_m_s2, gyr_rad_s, mag_uT, dt_s)
        out = np.empty((acc.shape[0], 4))
        if not self.use_mag:
            mag = None
        for i in range(acc.shape[0]):
            self.update(acc[i], gyr[i], None if mag is None else mag[i], None if dts is None else float(dts[i]))
            out[i] = self.quat
        return out


def _batch_inputs(
    acc: ArrayLike, gyr: ArrayLike, mag: ArrayLike | None, dt_s: ArrayLike | None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.float64] | None]:
    a = np.ascontiguousarray(acc, dtype=np.float64)
    g = np.ascontiguousarray(gyr, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or g.shape != a.shape:
        raise ValueError(f"acc and gyr must both have shape (N, 3), got {a.shape} and {g.shape}")
    m = None
    if mag is not None:
        m = np.ascontiguousarray(mag, dtype=np.float64)
        if m.shape != a.shape:
            raise ValueError(f"mag must have shape {a.shape}, got {m.shape}")
    d = None
    if dt_s is not None:
        d = np.asarray(dt_s, dtype=np.float64)
        if d.shape != (a.shape[0],):
            raise ValueError(f"dt_s must have shape ({a.shape[0]},), got {d.shape}")
    return a, g, m, d


def params_from_mapping(cls: type, values: Mapping[str, Any], filter_name: str) -> Any:
    """Build a params dataclass from a configuration mapping; unknown keys and bad values are errors."""
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        known = ", ".join(f"{n} (default {f.default!r})" for n, f in fields.items())
        raise FusionConfigError(
            f"{filter_name}: unknown parameter(s) {', '.join(unknown)}; known parameters: {known}"
        )
    kwargs: dict[str, Any] = {}
    for key, value in values.items():
        default = fields[key].default
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise FusionConfigError(f"{filter_name}: {key} must be true or false, got {value!r}")
        elif isinstance(default, int | float):
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise FusionConfigError(f"{filter_name}: {key} must be a finite number, got {value!r}")
            value = type(default)(value) if isinstance(default, float) else value
        kwargs[key] = value
    try:
        return cls(**kwargs)
    except FusionConfigError as exc:
        raise FusionConfigError(f"{filter_name}: {exc}") from None


def require(cond: bool, message: str) -> None:
    """Raise `FusionConfigError` with ``message`` unless ``cond`` (used in params ``__post_init__``)."""
    if not cond:
        raise FusionConfigError(message)
