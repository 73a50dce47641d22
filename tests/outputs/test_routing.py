"""Per-rule output routing: each rule's events reach the backend it names, one backend per name, all released.

On record backends (one per output name, each with that output's target names), through the real
pipeline (`bodypad.stages.build_stages`) and through `OutputStage` alone. The same routing into a
real X server: tests/outputs/test_run_x11.py; into the kernel's devices: test_uinput.py.
"""

from __future__ import annotations

import os
import time

import pytest

from bodypad.events import Neutral, Press, SetAxis
from bodypad.outputs import OutputStage, UnknownTargetError, target_set
from bodypad.outputs.record import RecordBackend
from bodypad.pipeline import Pipeline
from bodypad.pipeline.values import FeatureTick
from bodypad.rules import RulesStage, load_profile, make_frame
from bodypad.rules.engine import output_routes
from bodypad.stages import build_stages
from bodypad.transports import open_source
from tests.support import flight_run
from tests.support.outputs import ScriptStage


class Recorders(dict):
    """`open_backend` for the stage: a record backend per output name, with that output's targets, kept here."""

    def __call__(self, name: str) -> RecordBackend:
        assert name not in self, f"{name} opened twice"
        self[name] = RecordBackend(target_set(name))
        return self[name]


@pytest.fixture(scope="module")
def single_record_run(tmp_path_factory):
    """The flight run with the dry-run output ``record``: every event, of every rule, in one backend."""
    return flight_run.record_run(tmp_path_factory.mktemp("single"), output="record")


def test_each_rule_s_events_go_to_the_output_it_names_and_nothing_is_lost(tmp_path, single_record_run):
    routed = flight_run.record_run(tmp_path)  # the default output gamepad, the gear rule's own uinput
    profile = load_profile(flight_run.write_profile(tmp_path))
    where = {target: output or flight_run.DEFAULT_OUTPUT for output, target, _ in output_routes(profile)}
    assert set(where.values()) == {"gamepad", "uinput"} and where["g"] == "uinput"
    everything = single_record_run["record"]
    # the one-backend run split by each target's route is exactly what each routed backend received
    assert routed == {name: [c for c in everything if where[c[1]] == name] for name in ("gamepad", "uinput")}
    assert routed["uinput"] == [["press", "g"], ["release", "g"]]
    assert {c[1] for c in routed["gamepad"]} >= {"left_x", "left_y", "a"}


def test_the_command_line_output_replaces_the_default_only_not_a_rule_s_own(tmp_path, single_record_run):
    routed = flight_run.record_run(tmp_path, output="vgamepad")  # like --output vgamepad
    assert sorted(routed) == ["uinput", "vgamepad"]
    assert routed["uinput"] == [["press", "g"], ["release", "g"]]
    assert routed["vgamepad"] == [c for c in single_record_run["record"] if c[1] != "g"]
    # without --output, and without an output in the profile, the default is the log output
    assert sorted(flight_run.record_run(tmp_path, output=None)) == ["log", "uinput"]


def test_a_target_the_default_output_lacks_is_an_error_before_the_run():
    recorders = Recorders()
    source = open_source("sim://still?rate_hz=20&speed=max&duration_s=0.5")
    with pytest.raises(UnknownTargetError) as info:
        build_stages(source, "fps", "gamepad", truth_skeleton=True, open_backend=recorders)
    message = str(info.value)
    assert "\n" not in message and "the default output 'gamepad'" in message and "'output'" in message
    assert all(backend.closed for backend in recorders.values())


def test_stall_exception_and_close_release_every_backend():
    recorders = Recorders()
    stage = OutputStage(default="pynput", open_backend=recorders, stall_release_s=0.05)
    stage.process([Press("w"), SetAxis("left_x", 0.5, output="gamepad")])
    assert sorted(recorders) == ["gamepad", "pynput"]  # opened on first use
    deadline = time.monotonic() + 2.0
    while not all(b.held.neutral for b in recorders.values()) and time.monotonic() < deadline:
        time.sleep(0.005)
    assert recorders["pynput"].calls == [("press", "w"), ("release", "w")]
    assert recorders["gamepad"].calls == [("axis", "left_x", 0.5), ("axis", "left_x", 0.0)]
    stage.process([])  # ticks resume: both restored
    assert recorders["pynput"].held.buttons == ("w",) and recorders["gamepad"].held.axes == {"left_x": 0.5}
    assert stage.status()["held"] == ["gamepad:left_x", "pynput:w"]
    stage.process([Neutral(("left_x",), output="gamepad")])  # a stale sensor's rule: only its output
    assert recorders["gamepad"].held.neutral and recorders["pynput"].held.buttons == ("w",)
    stage.process([SetAxis("rt", 1.0, output="gamepad"), Neutral()])  # a profile switch: every backend
    assert all(b.held.neutral for b in recorders.values())
    stage.process([Press("w"), Press("a", output="gamepad")])
    stage.close()
    assert all(b.closed and b.held.neutral for b in recorders.values())
    assert recorders["gamepad"].calls[-1] == ("release", "a") and recorders["pynput"].calls[-1] == ("release", "w")

    recorders = Recorders()
    script = ScriptStage({0: [Press("w")], 1: [Press("a", output="gamepad")]}, fail_at=5)
    with pytest.raises(RuntimeError, match="injected failure"):
        Pipeline(open_source("sim://still?sensors=1&speed=max&duration_s=1"),
                 [script, OutputStage(default="uinput", open_backend=recorders)]).run()
    assert {name: b.calls[-1] for name, b in recorders.items()} == {"uinput": ("release", "w"),
                                                                   "gamepad": ("release", "a")}


PROFILE = """\
bodypad_profile: 1
output: pynput
rules:
  - {name: walk, when: {feature: gait.walking}, do: {key: w}}
"""
RELOADED = PROFILE + """\
  - {name: pad, output: gamepad, when: {feature: left_hand.raised}, do: {gamepad_button: a}}
"""


def test_a_reload_releases_every_backend_and_opens_a_newly_named_output_on_first_use(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(PROFILE)
    rules = RulesStage(path, check_every_s=0.0)
    recorders = Recorders()
    out = OutputStage(default=lambda: rules.engine.profile.output, open_backend=recorders, stall_release_s=None)
    out.prepare(output_routes(rules.engine.profile))
    assert sorted(recorders) == ["pynput"]

    def tick(t_s, **values):
        frame = make_frame({"gait.walking": False, "left_hand.raised": False, **values})
        return out.process(rules.process(FeatureTick(t_s, frame)))

    tick(0.0)
    tick(0.1, **{"gait.walking": True})
    assert recorders["pynput"].held.buttons == ("w",)
    path.write_text(RELOADED)
    st = os.stat(path)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**6))
    tick(0.2, **{"gait.walking": True})  # reloaded: W released; the new rules start disarmed
    assert recorders["pynput"].calls == [("press", "w"), ("release", "w")] and sorted(recorders) == ["pynput"]
    tick(0.3)
    tick(0.4, **{"left_hand.raised": True})
    assert sorted(recorders) == ["gamepad", "pynput"] and recorders["gamepad"].held.buttons == ("a",)
    out.close()
    assert recorders["gamepad"].calls == [("press", "a"), ("release", "a")]


def test_events_carry_the_output_their_rule_names_and_none_for_the_profile_s_own():
    from bodypad.rules import Engine, profile_from_text

    engine = Engine(profile_from_text("""\
bodypad_profile: 1
output: pynput
rules:
  - {name: walk, when: {feature: gait.walking}, do: {key: w}}
  - {name: fire, output: pynput, when: {feature: right_hand.raised}, do: {mouse_button: left}}
  - {name: pad, output: gamepad, when: {feature: left_hand.raised}, do: {gamepad_button: a}}
  - {name: roll, output: gamepad, analog: {feature: torso.lean_roll_deg, gain: 0.1}, do: {gamepad_axis: left_x}}
"""))
    off = {"gait.walking": False, "right_hand.raised": False, "left_hand.raised": False, "torso.lean_roll_deg": 0.0}
    engine.update(make_frame(off), 0.0)
    events = engine.update(make_frame({k: v for k, v in zip(off, [True, True, True, 5.0], strict=True)}), 0.1)
    # a rule naming the profile's output follows --output like the rest: None; another output is carried
    assert [(type(e).__name__, e.output) for e in events] == [("Press", None), ("Press", None),
                                                             ("Press", "gamepad"), ("SetAxis", "gamepad")]
    on = {k: v for k, v in zip(off, [True, True, True, 5.0], strict=True)}
    stale = engine.update(make_frame(on, stale=["torso.lean_roll_deg"]), 0.2)  # the roll rule's sensor went stale
    assert [(type(e).__name__, e.targets, e.output) for e in stale] == [("Neutral", ("left_x",), "gamepad")]
    assert engine.release_all(0.3)[0].output is None  # everything, on every backend
    assert Press("w", 0.1, "gamepad") == Press("w", 0.1)  # routing is not part of an event's value
