"""Which step detector the body's sensors allow, fed one tick at a time: phases and heel strikes per leg.

Order of preference (the first the sensor sites allow):

1. ``feet``: a sensor on each foot (sites ``left_foot`` and ``right_foot``): each foot's own detector
   (`bodypad.core.steps_foot`, Rampp et al.) gives its stance/swing phase and its initial contacts.
2. the shin/thigh sensors: the ankle-height rule of `bodypad.core.gait` (not handled here: `for_sites`
   returns None).
3. ``trunk``: a sensor on the pelvis (lower back), else on the chest: `bodypad.core.steps_trunk`
   (McCamley et al.) gives the contacts and their side. A trunk sensor does not see the phases, so they
   are modelled: from the tick that reports a contact the other leg swings for `SWING_FRACTION` of the
   last step interval (at most `MAX_SWING_S`), then both feet are down until the next contact. Counted
   from the report, not from the contact, so that the detector's delay (up to its ``latency_s``) does
   not leave both feet "down" between two steps.

Signals come from the fusion stage's mounted-frame samples per sensor (``Orientations.acc_m_s2``,
``gyr_rad_s``, and ``earlier`` when a tick holds several: each is fed at its own time) and its
orientation (mounted frame to world, z up). Foot axes are the segment frame when the sensor is
calibrated (``M·v``, M the mounting), otherwise the mounted frame itself (declare a ``mount`` that
makes the board's x point to the toe and y to the left). The trunk detector needs
only the world vertical, which fusion knows without calibration. Pure: no clocks, no I/O.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bodypad.core import quat as Q
from bodypad.core.frames import STANDARD_GRAVITY_M_S2
from bodypad.core.steps_foot import FootStepDetector, FootStepParams, foot_axes
from bodypad.core.steps_trunk import TrunkStepDetector, TrunkStepParams

__all__ = ["StepSource", "SWING_FRACTION", "MAX_SWING_S"]

SIDES = ("left", "right")
#: Modelled swing of the other leg after a trunk-detected contact: this fraction of the step interval.
SWING_FRACTION = 0.8
MAX_SWING_S = 0.6
_LEGS = ("left_thigh", "right_thigh", "left_shin", "right_shin")


class StepSource:
    """Feeds the foot or trunk detector from each tick's fusion output (see the module docstring)."""

    def __init__(self, kind: str, sensor_ids: dict[str, int], foot_params: FootStepParams | None = None,
                 trunk_params: TrunkStepParams | None = None) -> None:
        if kind not in ("feet", "trunk"):
            raise ValueError(f"kind must be 'feet' or 'trunk', got {kind!r}")
        self.kind = kind
        self.sensor_ids = dict(sensor_ids)
        self._feet = {side: FootStepDetector(foot_params) for side in SIDES}
        self._trunk = TrunkStepDetector(trunk_params)
        self.reset()

    @classmethod
    def for_sites(cls, sites: dict[int, str], foot_params: FootStepParams | None = None,
                  trunk_params: TrunkStepParams | None = None) -> StepSource | None:
        """The step source for sensor id -> site; None when the shin/thigh rule applies or nothing can."""
        by_site = {site: sid for sid, site in sites.items()}
        if "left_foot" in by_site and "right_foot" in by_site:
            return cls("feet", {s: by_site[f"{s}_foot"] for s in SIDES}, foot_params, trunk_params)
        if any(leg in by_site for leg in _LEGS):
            return None
        for site in ("pelvis", "chest"):
            if site in by_site:
                return cls("trunk", {"trunk": by_site[site]}, foot_params, trunk_params)
        return None

    @property
    def latency_s(self) -> float:
        """Longest delay from a heel strike's time stamp to the tick that reports it, seconds."""
        return self._feet["left"].params.latency_s if self.kind == "feet" else self._trunk.params.latency_s

    def reset(self) -> None:
        for det in self._feet.values():
            det.reset()
        self._trunk.reset()
        self._last: tuple[float, str, float] | None = None  # (contact s, side, reported at s)
        self._interval_s = MAX_SWING_S / SWING_FRACTION

    def update(self, t_s: float, value: Any, calibration: Any = None) -> tuple[dict[str, str], dict[str, list[float]]]:
        """Phases ("stance"/"swing") and heel-strike times per leg after one tick.

        `value`: the fusion stage's ``Orientations`` (``t_s``, ``quat``, ``updated``, ``acc_m_s2``,
        ``gyr_rad_s``); `calibration`: a ``Calibration`` or None.
        """
        strikes: dict[str, list[float]] = {"left": [], "right": []}
        acc_all = getattr(value, "acc_m_s2", None) or {}
        gyr_all = getattr(value, "gyr_rad_s", None) or {}
        if self.kind == "feet":
            for side in SIDES:
                sid = self.sensor_ids[side]
                cal = calibration.sensors.get(sid) if calibration is not None else None
                for t_i, acc, gyr in _samples(t_s, value, sid, acc_all, gyr_all):
                    if cal is not None:
                        acc, gyr = Q.rotate(cal.mount_quat, np.array([acc, gyr]))
                    ic = self._feet[side].update(t_i, *foot_axes(acc, gyr))
                    if ic is not None:
                        strikes[side].append(ic)
            return {side: self._feet[side].phase for side in SIDES}, strikes
        sid = self.sensor_ids["trunk"]
        q = value.quat.get(sid)
        for t_i, acc, gyr in _samples(t_s, value, sid, acc_all, gyr_all) if q is not None else ():
            world = Q.rotate(q, np.array([acc, gyr]))
            found = self._trunk.update(t_i, float(world[0, 2]) - STANDARD_GRAVITY_M_S2, float(world[1, 2]))
            if found is not None:
                ic, side = found
                if self._last is not None and 0.0 < ic - self._last[0] < 2.0:
                    self._interval_s = ic - self._last[0]
                self._last = (ic, side, t_s)
                strikes[side].append(ic)
        phase = {"left": "stance", "right": "stance"}
        if self._last is not None:
            _, side, reported = self._last
            if t_s - reported < min(SWING_FRACTION * self._interval_s, MAX_SWING_S):
                phase["right" if side == "left" else "left"] = "swing"
        return phase, strikes


def _samples(t_s: float, value: Any, sid: int, acc_all: dict[int, Any], gyr_all: dict[int, Any]) -> list[tuple]:
    """Sensor `sid`'s samples in this tick as ``(t_s, acc, gyr)``, oldest first: the earlier ones
    (``Orientations.earlier``, timed back from the tick by their age) and the latest; [] when not updated."""
    acc, gyr = acc_all.get(sid), gyr_all.get(sid)
    if acc is None or gyr is None or sid not in value.updated:
        return []
    earlier = (getattr(value, "earlier", None) or {}).get(sid, ())
    return [*((t_s - age_s, a, g) for age_s, a, g in earlier), (t_s, acc, gyr)]
