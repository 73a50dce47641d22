"""Shared pieces of the fault tests: a scenario and profile written to a folder, the real stages, a timeline probe."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import yaml

from bodypad.outputs import create_backend
from bodypad.sim.placement import DEFAULT_PLACEMENT
from bodypad.stages import build_stages
from bodypad.transports import open_source

BENCH = Path(__file__).resolve().parents[2] / "bench"
if str(BENCH) not in sys.path:
    sys.path.insert(0, str(BENCH))

from _common import CorruptBursts  # noqa: E402  (the soak benchmark's fault injector)

#: Sensor ids in the simulator's placement order.
CHEST, HEAD, LEFT_UPPER_ARM, RIGHT_UPPER_ARM, LEFT_FOREARM, RIGHT_FOREARM = range(6)
SENSORS = 10

#: Right hand up fires (reads chest, head, right upper arm and forearm); left hand up holds q (chest, head,
#: left upper arm and forearm).
PROFILE = """\
bodypad_profile: 1
name: faults
rules:
  - name: fire
    when: {feature: right_hand.raised}
    mode: hold
    do: {mouse_button: left}
  - name: left_up
    when: {feature: left_hand.raised}
    mode: hold
    do: {key: q}
"""

#: Both hands up from 0.5 s to 4 s, down for a second, then up again for good.
HANDS_UP_TWICE = {"name": "hands-up-twice", "steps": [
    {"action": "idle", "duration_s": 0.5},
    {"action": "raise_hand", "hand": "both", "duration_s": 3.5, "blend_s": 0.3},
    {"action": "idle", "duration_s": 1.0, "blend_s": 0.3},
    {"action": "raise_hand", "hand": "both", "duration_s": float("inf"), "blend_s": 0.3}]}

__all__ = ["CorruptBursts", "Timeline", "aligned_calibration", "fault_run", "write_files"]


def write_files(folder: Path, scenario: dict[str, Any] = HANDS_UP_TWICE, profile: str = PROFILE) -> tuple[Path, Path]:
    """The scenario and the profile as files in `folder`."""
    scenario_path = folder / "scenario.yaml"
    scenario_path.write_text(yaml.safe_dump(scenario, sort_keys=False))
    profile_path = folder / "profile.yaml"
    profile_path.write_text(profile)
    return scenario_path, profile_path


class Timeline:
    """Last stage: per tick, the source time, the events the output applied, what it holds and stale features."""

    name = "timeline"

    def __init__(self, rules: Any, features: Any, output: Any) -> None:
        self.rules, self.features, self.output = rules, features, output
        self.rows: list[tuple[float, list[Any], frozenset[str], frozenset[str]]] = []

    def process(self, events: Any) -> Any:
        stale = frozenset(name for name, value in self.features.frame.items() if not value.fresh)
        self.rows.append((float(self.rules.t_s), list(events), self.output.backend.held.targets(), stale))
        return events

    def close(self) -> None:
        pass

    def held_at(self, t_s: float) -> frozenset[str]:
        """What the output held at the last tick at or before `t_s`."""
        return self._at(t_s, 2)

    def stale_at(self, t_s: float) -> frozenset[str]:
        """The stale features at the last tick at or before `t_s`."""
        return self._at(t_s, 3)

    def _at(self, t_s: float, column: int) -> frozenset[str]:
        found: frozenset[str] = frozenset()
        for row in self.rows:
            if row[0] > t_s:
                break
            found = row[column]
        return found


def fault_run(url: str, profile: Path) -> tuple[Any, list[Any], Timeline]:
    """The source, the stages `bodypad.stages.build_stages` makes for `profile` with the simulator's ground-truth
    skeleton (fusion and skeleton replaced, no calibration needed) and the record output, then a timeline."""
    source = open_source(url)
    stages = build_stages(source, str(profile), None, truth_skeleton=True, backend=create_backend("record"))
    by_name = {s.name: s for s in stages}
    timeline = Timeline(by_name["rules"], by_name["features"], by_name["output"])
    return source, [*stages, timeline], timeline


def aligned_calibration(path):
    """A calibration for ``sim://...&mount=aligned``: every board sits square on its segment."""
    sensors = {str(i): {"segment": segment, "mount_quat": [1.0, 0.0, 0.0, 0.0], "world_yaw_rad": 0.0,
                        "heading_resolved": True, "cue_deg": 0.0, "still_deg": 0.0}
               for i, segment in enumerate(DEFAULT_PLACEMENT)}
    path.write_text(json.dumps({"format": "bodypad-calibration", "version": 1, "t_s": 0.0, "recenter_yaw_rad": 0.0,
                                "sensors": sensors}))
    return path
