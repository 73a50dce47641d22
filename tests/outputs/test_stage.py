"""OutputStage and the stall watchdog, on the record backend (the X11 and uinput tests repeat this on real devices)."""

from __future__ import annotations

import threading
import time

import pytest

from bodypad.events import MouseMove, Neutral, Press, Release, SetAxis, Tap
from bodypad.outputs import OutputStage, StallWatchdog, create_backend
from bodypad.pipeline import Pipeline
from bodypad.transports import open_source
from tests.support.outputs import PausingSource, ScriptStage


def wait_until(predicate, timeout=2.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


def test_process_applies_in_order_syncs_once_and_passes_the_events_on():
    out = create_backend("record")
    stage = OutputStage(out, stall_release_s=None)
    events = [Press("w"), MouseMove(1.0, 2.0), Tap("mouse_left")]
    assert stage.process(events) is events
    assert out.calls == [("press", "w"), ("move", 1, 2), ("press", "mouse_left"), ("release", "mouse_left")]
    assert out.syncs == 1
    assert stage.process([]) == [] and out.syncs == 1  # nothing to deliver
    assert stage.process((Release("w"),)) == (Release("w"),)  # a tuple is a sequence too
    for wrong in (Release("w"), {"not": "events"}):  # a chain built wrong says so at its first tick
        with pytest.raises(TypeError, match="expected a list of input events"):
            stage.process(wrong)
    stage.close()
    assert out.closed and out.held.neutral
    assert stage.status() == {"backend": "record", "ticks": 3, "events": 4, "stalls": 0, "held": []}


def test_close_releases_everything_and_stops_the_watchdog():
    out = create_backend("record")
    stage = OutputStage(out, stall_release_s=0.05)
    stage.process([Press("w"), SetAxis("rt", 0.5)])
    assert stage.watchdog is not None and stage.watchdog.running
    stage.close()
    assert not stage.watchdog.running
    assert out.calls[-2:] == [("release", "w"), ("axis", "rt", 0.0)]
    stage.close()


def test_watchdog_releases_after_the_timeout_rearms_and_restores_on_resume():
    out = create_backend("record")
    stage = OutputStage(out, stall_release_s=0.05)
    stage.process([Press("ctrl"), Press("w"), SetAxis("left_x", 0.5)])
    fed = time.monotonic()
    assert wait_until(lambda: out.held.neutral)
    assert time.monotonic() - fed >= 0.05
    assert out.calls[-3:] == [("release", "w"), ("release", "ctrl"), ("axis", "left_x", 0.0)]
    out.clear()
    # resume: what was held comes back first (same order), then this tick's events
    stage.process([Tap("space")])
    assert out.calls == [("press", "ctrl"), ("press", "w"), ("axis", "left_x", 0.5), ("press", "space"),
                         ("release", "space")]
    # re-armed: a second stall is caught too
    assert wait_until(lambda: out.held.neutral) and stage.stalls == 2
    stage.close()


def test_a_resumed_tick_that_releases_a_target_wins_over_the_restore():
    out = create_backend("record")
    stage = OutputStage(out, stall_release_s=0.03)
    stage.process([Press("w"), Press("a")])
    assert wait_until(lambda: out.held.neutral)
    out.clear()
    stage.process([Release("w")])
    assert out.calls == [("press", "a")]  # no press-release blip of w
    stage.close()


def test_release_targets_during_a_stall_is_not_undone_by_the_restore():
    out = create_backend("record")
    stage = OutputStage(out, stall_release_s=0.03)
    stage.process([Press("w"), Press("a")])
    assert wait_until(lambda: out.held.neutral)
    stage.release_targets(["w"])  # the sensor behind w went stale meanwhile
    out.clear()
    stage.process([])
    assert out.calls == [("press", "a")]
    stage.release_all()
    assert out.held.neutral
    stage.close()


def test_no_restore_when_disabled():
    out = create_backend("record")
    stage = OutputStage(out, stall_release_s=0.03, restore_after_stall=False)
    stage.process([Press("w")])
    assert wait_until(lambda: out.held.neutral)
    out.clear()
    stage.process([])
    assert out.calls == []
    stage.close()


def test_neutral_event_on_resume_clears_the_restore():
    out = create_backend("record")
    stage = OutputStage(out, stall_release_s=0.03)
    stage.process([Press("w")])
    assert wait_until(lambda: out.held.neutral)
    out.clear()
    stage.process([Neutral(reason="profile switch")])
    stage.process([])
    assert out.calls == []
    stage.close()


def test_the_watchdog_is_quiet_while_ticks_keep_coming_and_is_not_armed_before_the_first():
    stalls = []
    dog = StallWatchdog(0.05, lambda: stalls.append(time.monotonic()))
    dog.start()
    time.sleep(0.1)
    assert stalls == []  # never fed: not armed
    for _ in range(30):
        dog.feed()
        time.sleep(0.01)
    assert stalls == []
    assert wait_until(lambda: len(stalls) == 1)
    time.sleep(0.1)
    assert len(stalls) == 1  # once per stall
    assert dog.feed() is True and dog.feed() is False
    dog.stop()
    assert not dog.running
    with pytest.raises(ValueError):
        StallWatchdog(0, lambda: None)


def test_a_failing_release_in_the_watchdog_is_logged_and_the_thread_survives(caplog):
    calls = []

    def on_stall():
        calls.append(1)
        raise OSError("device gone")

    dog = StallWatchdog(0.02, on_stall)
    dog.start()
    dog.feed()
    assert wait_until(lambda: len(calls) == 1)
    dog.feed()
    assert wait_until(lambda: len(calls) == 2)
    assert dog.running
    dog.stop()
    assert "releasing failed" in caplog.text


def test_in_a_real_pipeline_an_exception_in_any_stage_releases_everything():
    out = create_backend("record")
    stage = ScriptStage({0: [Press("w"), SetAxis("lt", 1.0)]}, fail_at=20)
    with pytest.raises(RuntimeError, match="injected failure"):
        Pipeline(open_source("sim://still?sensors=1&speed=max&duration_s=1"), [stage, OutputStage(out)]).run()
    assert out.calls == [("press", "w"), ("axis", "lt", 1.0), ("release", "w"), ("axis", "lt", 0.0)]
    assert out.closed


def test_in_a_real_pipeline_a_silent_source_trips_the_watchdog_once():
    out = create_backend("record")
    stage = ScriptStage({0: [Press("w")]})
    output = OutputStage(out, stall_release_s=0.1)
    source = PausingSource("sim://still?sensors=1&rate_hz=100", pause_at_s=0.15, pause_s=0.3)
    summary = Pipeline(source, [stage, output]).run(duration_s=0.6)
    assert summary.reason == "duration"
    assert output.stalls == 1
    assert out.calls == [("press", "w"), ("release", "w"), ("press", "w"), ("release", "w")]


def test_the_watchdog_and_the_pipeline_thread_never_interleave_inside_a_tick():
    out = create_backend("record")
    stage = OutputStage(out, stall_release_s=0.001, restore_after_stall=False)
    stop = threading.Event()
    tick = [Press("w"), Press("a"), Release("w"), Release("a")]  # a release-all inside would reorder these

    def ticker():
        while not stop.is_set():
            stage.process(tick)
            time.sleep(0.002)  # room for the watchdog to fire between ticks (nothing held then)

    thread = threading.Thread(target=ticker)
    thread.start()
    time.sleep(0.3)
    stop.set()
    thread.join()
    stage.close()
    expected = [("press", "w"), ("press", "a"), ("release", "w"), ("release", "a")]
    assert len(out.calls) >= 40 and out.calls == expected * (len(out.calls) // 4)
