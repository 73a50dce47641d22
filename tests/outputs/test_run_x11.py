"""No stuck key through the real `bodypad run` (FPS profile, pynput) into a real X server, and per-rule routing.

Each run is the real command in its own process: ``bodypad run sim://walk-early.yaml --profile fps
--output pynput --calibration FILE`` into Xvfb, with a separate X client (xclient.py) printing every
event. The scenario marches on the spot from its first second, and the saved calibration (made by
`bodypad calibrate` in the `fps_calibration` fixture) lets the skeleton act without the calibration
prelude, so the walk rule holds W a few seconds in.

How release times are measured: `sent` is `time.monotonic()` in this process just before the signal
(or, in-process, just before the injected exception is raised); the KeyRelease's time is when this
process read the X client's line for it (`XObserver`, the same monotonic clock). That includes the
X client printing and the pipe, so it is an upper bound of the time from the signal to the X server
delivering the release.

The exit status after SIGTERM or the first Ctrl-C is 0, the run summary's reason ``terminated`` /
``interrupted`` (docs/outputs.md, "No stuck inputs").
"""

from __future__ import annotations

import json
import os
import signal
import time

import pytest

from tests.support import flight_run
from tests.support.x11 import SIM_RATE, bodypad_run, keys_only, wait_for_press

#: Signal (or exception) to KeyRelease must take less than this (seconds).
RELEASE_WITHIN_S = 0.100
#: Shin sensors (ids 8, 9): gait.walking reads them, so the walk rule goes stale when they fall silent.
SILENCE_AT_S = 5.0
SILENT_SHINS = f"dropout=8:{SILENCE_AT_S:g}-600,9:{SILENCE_AT_S:g}-600"


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_to_bodypad_run_while_w_is_held_releases_it_within_100_ms(signum, walk_early, fps_calibration,
                                                                            x_observer, x_display, tmp_path):
    summary = tmp_path / "summary.json"
    proc = bodypad_run(f"sim://{walk_early}?{SIM_RATE}", fps_calibration, "--profile", "fps", "--output", "pynput",
                       "--duration", "120", "--summary", str(summary), display=x_display)
    try:
        wait_for_press(x_observer, proc)
        time.sleep(0.3)  # held for a while: the pipeline is in its steady loop
        sent = time.monotonic()
        os.kill(proc.pid, signum)
        released = x_observer.wait_for("KeyRelease w", timeout=5.0)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    name = signal.Signals(signum).name
    print(f"{name}: KeyRelease w {1000 * (released - sent):.1f} ms after the signal")
    assert released - sent < RELEASE_WITHIN_S, f"KeyRelease came {1000 * (released - sent):.1f} ms after {name}"
    assert proc.returncode == 0, err
    assert "Traceback" not in err and out == ""
    assert json.loads(summary.read_text())["reason"] == ("terminated" if signum == signal.SIGTERM else "interrupted")
    assert keys_only(x_observer.collect()) == ["KeyPress w", "KeyRelease w"]


class RaiseWhenHeld:
    """A stage that raises `after_s` seconds after the output backend started holding `key`."""

    name = "fault"

    def __init__(self, output, key: str, after_s: float) -> None:
        self.output, self.key, self.after_s = output, key, after_s
        self.held_since: float | None = None
        self.raised_at: float | None = None

    def process(self, value):
        if self.held_since is None and self.key in self.output.backend.held.buttons:
            self.held_since = time.monotonic()
        if self.held_since is not None and time.monotonic() - self.held_since >= self.after_s:
            self.raised_at = time.monotonic()
            raise RuntimeError("injected failure")
        return value

    def close(self) -> None:
        pass


def test_an_exception_in_a_stage_of_the_real_pipeline_releases_w_within_100_ms(walk_early, fps_calibration,
                                                                                x_observer):
    from bodypad.pipeline import Pipeline
    from bodypad.stages import build_stages
    from bodypad.transports import open_source

    source = open_source(f"sim://{walk_early}?{SIM_RATE}")
    stages = build_stages(source, "fps", "pynput", calibration=fps_calibration)
    fault = RaiseWhenHeld(stages[-1], "w", after_s=0.3)
    stages.insert(stages.index(next(s for s in stages if s.name == "features")), fault)  # between skeleton and features
    with pytest.raises(RuntimeError, match="injected failure"):
        Pipeline(source, stages).run(duration_s=120)
    released = x_observer.wait_for("KeyRelease w", timeout=5.0)
    assert fault.raised_at is not None
    print(f"exception: KeyRelease w {1000 * (released - fault.raised_at):.1f} ms after the raise")
    assert released - fault.raised_at < RELEASE_WITHIN_S
    assert keys_only(x_observer.collect()) == ["KeyPress w", "KeyRelease w"]
    assert all(b.held.neutral and b.closed for b in stages[-1].backends.values())


def test_the_shin_sensors_going_silent_release_w_while_the_run_goes_on(walk_early, fps_calibration, x_observer,
                                                                      x_display):
    url = f"sim://{walk_early}?{SIM_RATE}&{SILENT_SHINS}&duration_s={SILENCE_AT_S + 2:g}"
    # the oracle: the same run at full speed with the dry-run output (source times of W's press and release)
    oracle = bodypad_run(url + "&speed=max", fps_calibration, "--profile", "fps", "--output", "log")
    out, err = oracle.communicate(timeout=300)
    assert oracle.returncode == 0, err
    walk = [json.loads(line) for line in out.splitlines() if json.loads(line)["target"] == "w"]
    assert [e["op"] for e in walk] == ["press", "release"]
    t_press_s, t_release_s = walk[0]["t_s"], walk[1]["t_s"]
    assert t_press_s < SILENCE_AT_S < t_release_s < SILENCE_AT_S + 1.0  # released by the silence, not the end

    proc = bodypad_run(url, fps_calibration, "--profile", "fps", "--output", "pynput", display=x_display)
    try:
        pressed = wait_for_press(x_observer, proc)
        released = x_observer.wait_for("KeyRelease w", timeout=30.0)
        still_running = proc.poll() is None
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert still_running  # the rule released W, not the end of the run
    # real time: the silence began (SILENCE_AT_S - t_press_s) after the press; the rule lets go once
    # the shins' data is stale (0.25 s without a sample)
    after_silence_s = (released - pressed) - (SILENCE_AT_S - t_press_s)
    print(f"silence: KeyRelease w {1000 * after_silence_s:.0f} ms after the shin sensors fell silent "
          f"(dry run: {1000 * (t_release_s - SILENCE_AT_S):.0f} ms of source time)")
    assert keys_only(x_observer.collect()) == ["KeyPress w", "KeyRelease w"]


def test_a_rule_s_own_output_reaches_x_while_the_others_go_to_the_default_output(tmp_path, fps_calibration,
                                                                               x_observer, x_display):
    profile = flight_run.write_profile(tmp_path)
    profile.write_text(profile.read_text().replace("output: uinput", "output: pynput"))  # gear: G into X
    url = f"sim://{flight_run.SCENARIO}?{SIM_RATE}&speed=max&duration_s=3.6"

    dry = bodypad_run(url, fps_calibration, "--profile", str(profile), "--output", "log", display=x_display)
    dry_out, err = dry.communicate(timeout=300)
    assert dry.returncode == 0, err
    dry_calls = [json.loads(line) for line in dry_out.splitlines()]
    assert x_observer.collect(quiet_s=0.5) == []  # --output log is a dry run: even G went to the log
    gear = [c["op"] for c in dry_calls if c["target"] == "g"]
    assert gear == ["tap"]

    routed = bodypad_run(url, fps_calibration, "--profile", str(profile), display=x_display)
    out, err = routed.communicate(timeout=300)
    assert routed.returncode == 0, err
    calls = [json.loads(line) for line in out.splitlines()]
    # no --output and no output in the profile: the default output is log; the gear rule's own is pynput
    assert x_observer.collect(quiet_s=0.5) == ["KeyPress g", "KeyRelease g"]
    assert not [c for c in calls if c["target"] == "g"]
    assert {c["target"] for c in calls} == {c["target"] for c in dry_calls if c["target"] != "g"} >= {"left_x", "a"}
