"""User-facing filter names (as in a profile's or body file's ``fusion:``) mapped to filter classes."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from bodypad.core.fusion.algorithm2 import Algorithm2Filter
from bodypad.core.fusion.base import FusionConfigError, OrientationFilter
from bodypad.core.fusion.gravity_ekf import GravityEkfFilter
from bodypad.core.fusion.vqf_filter import VqfFilter

#: The filter used when none is named.
DEFAULT_FILTER = "vqf"

FILTERS: dict[str, type[OrientationFilter]] = {
    VqfFilter.name: VqfFilter,
    GravityEkfFilter.name: GravityEkfFilter,
    Algorithm2Filter.name: Algorithm2Filter,
}


def filter_names() -> list[str]:
    """The registered names, default first."""
    return [DEFAULT_FILTER] + sorted(n for n in FILTERS if n != DEFAULT_FILTER)


def filter_class(name: str) -> type[OrientationFilter]:
    """The class registered under ``name``; `FusionConfigError` naming the choices if unknown."""
    try:
        return FILTERS[name]
    except (KeyError, TypeError):
        choices = ", ".join(
            f"{n} ({FILTERS[n].summary})" if FILTERS[n].summary else n for n in filter_names()
        )
        raise FusionConfigError(f"unknown fusion filter {name!r}; choose one of: {choices}") from None


def make_filter(
    name: str = DEFAULT_FILTER,
    rate_hz: float = 100.0,
    *,
    use_mag: bool = False,
    params: Mapping[str, Any] | Any = None,
) -> OrientationFilter:
    """A new filter by name, sampling rate (Hz), 6D/9D and optional params (mapping or dataclass).

    ``use_mag`` is ignored (6D) for filters that cannot use a magnetometer.
    """
    cls = filter_class(name)
    return cls(rate_hz, use_mag=use_mag and cls.supports_mag, params=params)
