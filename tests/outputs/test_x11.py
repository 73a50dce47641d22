"""Keyboard and mouse into a real X server: Xvfb, a real X client window, pynput through a real Pipeline.

No stuck inputs (DESIGN.md): the normal end, an exception in a stage and a stalled source end with
the KeyRelease seen by the X client. SIGTERM, SIGINT, an exception and a sensor going silent
through the real `bodypad run` and the real rule engine: test_run_x11.py.
"""

from __future__ import annotations

import pytest

from bodypad.events import MouseMove, Press, Release, Tap
from bodypad.outputs import OutputStage
from bodypad.pipeline import Pipeline
from bodypad.transports import open_source
from tests.support.outputs import PausingSource, ScriptStage
from tests.support.x11 import POINTER_START

#: An exception to KeyRelease must be faster than this (seconds).
RELEASE_WITHIN_S = 0.100


def test_scripted_events_reach_the_x_client_exactly_and_in_order(x_observer, pynput_output):
    script = {
        1: [Press("w")],
        **{n: [MouseMove(0.75, 0.5)] for n in range(2, 10)},  # 8 x (0.75, 0.5) px = 6 px right, 4 px down
        10: [MouseMove(-2.5, 0.0)],  # -2 px now, -0.5 px kept ...
        11: [MouseMove(-0.5, 0.0)],  # ... and completed here: -1 px
        12: [Tap("mouse_left")],
        13: [Press("mouse_right")],
        14: [Release("mouse_right")],
        15: [Release("w")],
        16: [Tap("space")],
    }
    stage = ScriptStage(script)
    summary = Pipeline(open_source("sim://still?sensors=1&speed=max&duration_s=0.3"),
                       [stage, OutputStage(pynput_output)]).run()
    assert summary.reason == "end of stream"
    assert stage.n == 61  # 0.3 s at 200 Hz, ticks 0..60
    x0, y0 = POINTER_START
    # whole pixels per tick from the sub-pixel sums: (0,0) (1,1) (1,0) (1,1) (0,0) (1,1) (1,0) (1,1), then -2, -1
    positions = [(1, 1), (2, 1), (3, 2), (4, 3), (5, 3), (6, 4), (4, 4), (3, 4)]
    expected = (["KeyPress w"] + [f"MotionNotify {x0 + dx} {y0 + dy}" for dx, dy in positions]
                + ["ButtonPress 1", "ButtonRelease 1", "ButtonPress 3", "ButtonRelease 3", "KeyRelease w",
                   "KeyPress space", "KeyRelease space"])
    x_observer.wait_for("KeyRelease space")
    assert x_observer.collect(quiet_s=0.3) == expected


def test_a_key_held_at_the_end_of_the_stream_is_released(x_observer, pynput_output):
    stage = ScriptStage({0: [Press("w"), Press("shift")]})
    Pipeline(open_source("sim://still?sensors=1&speed=max&duration_s=0.1"), [stage, OutputStage(pynput_output)]).run()
    x_observer.wait_for("KeyRelease w")
    # released in reverse press order: the modifier last
    assert x_observer.collect() == ["KeyPress w", "KeyPress Shift_L", "KeyRelease Shift_L", "KeyRelease w"]


def test_an_exception_in_a_stage_while_w_is_held_releases_it(x_observer, pynput_output):
    stage = ScriptStage({0: [Press("w")]}, fail_at=40)
    pipeline = Pipeline(open_source("sim://still?sensors=1&rate_hz=200"), [stage, OutputStage(pynput_output)])
    with pytest.raises(RuntimeError, match="injected failure"):
        pipeline.run(duration_s=10)
    released = x_observer.wait_for("KeyRelease w")
    assert stage.failed_at is not None
    print(f"exception: KeyRelease {1000 * (released - stage.failed_at):.1f} ms after the raise")
    assert released - stage.failed_at < RELEASE_WITHIN_S
    assert x_observer.collect() == ["KeyPress w", "KeyRelease w"]
    assert pynput_output.held.neutral


def test_the_stall_watchdog_releases_w_when_the_source_stops_and_restores_it_when_it_resumes(x_observer,
                                                                                           pynput_output):
    stage = ScriptStage({0: [Press("w")]})
    output = OutputStage(pynput_output, stall_release_s=0.25)
    source = PausingSource("sim://still?sensors=1&rate_hz=100", pause_at_s=0.3, pause_s=0.6)
    summary = Pipeline(source, [stage, output]).run(duration_s=1.2)
    assert summary.reason == "duration"
    pressed = x_observer.wait_for("KeyPress w")
    stall_release = x_observer.wait_for("KeyRelease w")
    restored = x_observer.wait_for("KeyPress w")
    final_release = x_observer.wait_for("KeyRelease w")
    last_tick_before = max(t for t in stage.tick_times if t < stall_release)
    first_tick_after = min(t for t in stage.tick_times if t > stall_release)
    assert 0.25 <= stall_release - last_tick_before < 0.25 + 0.08
    assert first_tick_after - last_tick_before > 0.5  # the source really was silent
    assert 0 <= restored - first_tick_after < 0.05
    assert pressed < stall_release < restored < final_release
    assert output.stalls == 1
    assert x_observer.collect() == ["KeyPress w", "KeyRelease w", "KeyPress w", "KeyRelease w"]
