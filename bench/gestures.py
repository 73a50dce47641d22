"""Gesture detection of the shipped profiles, scored against the simulator's ground truth (issue 6).

For each profile the matching demo scenario and the distractor scenarios (``bench/scenarios/``:
idle sway, talking with the hands, walking around, turning the head, small moves) are played through
the pipeline as `bodypad run` builds it (`bodypad.stages.build_stages`: fusion -> skeleton -> features
-> rules -> output, here the in-memory ``record`` backend) from ``sim://SCENARIO?speed=max`` with the
simulator's IMU noise on. A distractor is played once for all profiles: the fusion and skeleton
stages run once and every profile's own features, rules and output stages take the same poses
(`ProfileBranches`). The output stage's stall watchdog is off: at ``speed=max`` wall-clock pauses of
a busy machine say nothing about the source's timing. Every press or tap the rules emit
is matched to the scenario's scripted gestures (`Simulation.events`) through the table
`EXPECTED` below: the first matching output inside a gesture's window (from its start minus
`EARLY_S` to its end plus `LATE_S`) detects it, with delay = emitted source time minus the time the
pose is reached (`Event.t_active_s`; for a swipe mid-sweep). Outputs that detect nothing are false
triggers. Analog outputs (mouse motion, gamepad axes) are not scored here.

Every scenario starts with the calibration routine (``prelude: calibration``), from which the
skeleton stage calibrates itself as on a person. ``--truth-poses`` replaces fusion and skeleton by
the simulator's ground-truth pose (`bodypad.stages.truth.TruthPoseStage`), a reference that
separates the features and rules from the reconstruction; the output says which pose source ran.

Usage: python bench/gestures.py [--profile NAME ...] [--seed 0] [--truth-poses] [--json]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import emit_json, print_table  # noqa: E402
from bodypad.events import Press, Tap  # noqa: E402
from bodypad.outputs import create_backend  # noqa: E402
from bodypad.pipeline import Pipeline  # noqa: E402
from bodypad.sim.scenario import read_scenario  # noqa: E402
from bodypad.stages import build_stages  # noqa: E402
from bodypad.transports import open_source  # noqa: E402

SCENARIOS = Path(__file__).resolve().parent / "scenarios"
DISTRACTORS = ("idle-sway", "talking-hands", "walking-around", "head-turns", "small-moves")
DEMO = {"fps": "fps-demo", "flight": "flight-demo", "powerpoint": "slides-demo"}
#: A detection may come this much before a gesture's start, or after its end, seconds.
EARLY_S = 0.1
LATE_S = 0.5
#: Seconds played after a scenario's last scripted step.
TAIL_S = 2.0


def _swipe_target(event: Any, next_key: str, previous_key: str) -> str:
    return next_key if event.detail.get("direction") == "right" else previous_key


#: profile -> scenario event kind -> function(event) giving the output target it should cause
#: (None: the gesture is meant to cause no press/tap in this profile). Kinds not listed cause nothing.
EXPECTED: dict[str, dict[str, Any]] = {
    "fps": {
        "walk_in_place": lambda e: "w",
        "walk": lambda e: "w",
        "turn": lambda e: "w",
        "raise_hand": lambda e: {"right": "mouse_left", "both": "mouse_left", "left": "r"}[e.side],
        "crouch": lambda e: "ctrl",
        "jump": lambda e: "space",
    },
    "flight": {
        "raise_hand": lambda e: "a" if e.side == "left" else None,
    },
    "powerpoint": {
        "swipe": lambda e: _swipe_target(e, "page_down", "page_up"),
        "raise_hand": lambda e: "b" if e.side == "both" else None,
    },
}
#: Extra outputs that a gesture legitimately brings along (not false): sprinting while running in place.
COMPANIONS: dict[str, dict[str, tuple[str, ...]]] = {
    "fps": {"walk_in_place": ("shift",), "walk": ("shift",), "turn": ("shift",)},
}


class EventLog:
    """Stage between rules and output: keeps every (source time, event) that passes."""

    name = "event-log"

    def __init__(self) -> None:
        self.events: list[tuple[float, Any]] = []

    def process(self, value: Any) -> Any:
        for event in value:
            self.events.append((float(getattr(event, "t_s", 0.0)), event))
        return value

    def close(self) -> None:
        pass


def scenario_url(name: str, seed: int) -> tuple[str, float]:
    path = SCENARIOS / f"{name}.yaml"
    spec = read_scenario(path if path.exists() else name)
    scripted = spec.scripted_s
    where = str(path) if path.exists() else name
    duration = scripted + TAIL_S
    return f"sim://{where}?speed=max&seed={seed}&duration_s={duration:g}", duration


class ProfileBranches:
    """Stage after the skeleton: hands each pose to every profile's own stages (features, rules, event
    log, output) in turn; returns None (the branches are the end of the pipeline)."""

    name = "profiles"

    def __init__(self, branches: dict[str, list[Any]]) -> None:
        self.branches = branches

    def process(self, value: Any) -> None:
        for stages in self.branches.values():
            v = value
            for stage in stages:
                v = stage.process(v)
                if v is None:
                    break
        return None

    def close(self) -> None:
        for stages in self.branches.values():
            for stage in reversed(stages):
                stage.close()


def play(profiles: list[str], scenario: str, seed: int, truth: bool) -> dict[str, dict[str, Any]]:
    """Play `scenario` once through the pose stages and each of `profiles`' own stages; scores by profile."""
    url, duration_s = scenario_url(scenario, seed)
    source = open_source(url)
    head: list[Any] | None = None
    branches: dict[str, list[Any]] = {}
    logs: dict[str, EventLog] = {}
    for profile in profiles:
        stages = build_stages(source, profile, None, truth_skeleton=truth, backend=create_backend("record"),
                              stage_options={"stall_release_s": None})
        split = next(i for i, stage in enumerate(stages) if stage.name == "features")
        if head is None:
            head = stages[:split]
        logs[profile] = EventLog()
        branches[profile] = [*stages[split:-1], logs[profile], stages[-1]]
    assert head is not None
    Pipeline(source, [*head, ProfileBranches(branches)]).run()
    return {profile: score(profile, source.simulation.events, logs[profile].events, duration_s, PRELUDE_S)
            for profile in profiles}


#: Every scenario starts with the calibration routine; what the body does during it (the routine's
#: few steps) is calibration, not a gesture to detect. Outputs during it still count as false.
PRELUDE_S = read_scenario("calibration").scripted_s


def score(profile: str, truth_events: list[Any], emitted: list[tuple[float, Any]], duration_s: float,
          scored_from_s: float = 0.0) -> dict[str, Any]:
    """Detections, misses, false triggers and delays of `emitted` against `truth_events`.

    Scripted gestures starting before `scored_from_s` are not expected; false triggers per minute
    are over the whole `duration_s`.
    """
    table = EXPECTED[profile]
    companions = COMPANIONS.get(profile, {})
    expected = []
    for event in truth_events:
        if event.t_start_s < scored_from_s:
            continue
        if event.kind in table and (target := table[event.kind](event)) is not None:
            expected.append((event, target))
    outputs = [(t, e.target) for t, e in emitted if isinstance(e, Press | Tap)]
    used = [False] * len(outputs)
    delays_ms = []
    for event, target in expected:
        lo, hi = event.t_start_s - EARLY_S, event.t_end_s + LATE_S
        for i, (t, name) in enumerate(outputs):
            if not used[i] and name == target and lo <= t <= hi:
                used[i] = True
                delays_ms.append(1000.0 * (t - event.t_active_s))
                break
    for i, (t, name) in enumerate(outputs):  # companions of a matched gesture are not false
        if not used[i]:
            for event in truth_events:
                if name in companions.get(event.kind, ()) and event.t_start_s <= t <= event.t_end_s + LATE_S:
                    used[i] = True
    false = [outputs[i] for i in range(len(outputs)) if not used[i]]
    ordered = sorted(delays_ms)

    def pct(q: float) -> float | None:
        if not ordered:
            return None
        return round(ordered[min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))], 1)

    return {"expected": len(expected), "detected": len(delays_ms), "missed": len(expected) - len(delays_ms),
            "false": len(false), "false_per_min": round(60.0 * len(false) / duration_s, 2),
            "median_delay_ms": pct(0.5), "p95_delay_ms": pct(0.95),
            "false_outputs": [f"{name}@{t:.2f}s" for t, name in false]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--profile", action="append", choices=sorted(DEMO), help="only these profiles")
    parser.add_argument("--seed", type=int, default=0, help="simulator seed (noise, sway)")
    parser.add_argument("--json", action="store_true", help="end with one JSON object")
    parser.add_argument("--truth-poses", action="store_true",
                        help="pose the body from the simulator's ground truth instead of fusion + skeleton "
                        "(a reference: it separates the features and rules from the reconstruction)")
    args = parser.parse_args()
    truth = args.truth_poses
    pose_source = ("simulator ground truth (fusion and skeleton bypassed)" if truth
                   else "fusion + skeleton, calibrated from each scenario's calibration prelude")
    print(f"pose: {pose_source}; seed {args.seed}")
    profiles = args.profile or sorted(DEMO)
    played: dict[str, dict[str, dict[str, Any]]] = {p: {} for p in profiles}
    for profile in profiles:
        played[profile][DEMO[profile]] = play([profile], DEMO[profile], args.seed, truth)[profile]
    for scenario in DISTRACTORS:
        for profile, r in play(profiles, scenario, args.seed, truth).items():
            played[profile][scenario] = r
    results: dict[str, dict[str, Any]] = {}
    rows = []
    for profile in profiles:
        results[profile] = {}
        for scenario in (DEMO[profile], *DISTRACTORS):
            r = results[profile][scenario] = played[profile][scenario]
            rows.append([profile, scenario, r["expected"], r["detected"], r["missed"], r["false"],
                         r["false_per_min"], "-" if r["median_delay_ms"] is None else r["median_delay_ms"],
                         "-" if r["p95_delay_ms"] is None else r["p95_delay_ms"],
                         " ".join(r["false_outputs"][:4]) or "-"])
    print_table(["profile", "scenario", "expected", "detected", "missed", "false", "false/min", "median ms",
                 "p95 ms", "false outputs"], rows)
    if args.json:
        emit_json({"profiles": {p: {s: {k: v for k, v in r.items() if k != "false_outputs"}
                                    for s, r in sc.items()} for p, sc in results.items()},
                   "pose_source": pose_source, "seed": args.seed})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
