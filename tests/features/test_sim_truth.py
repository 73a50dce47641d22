"""Features on the simulator's ground-truth poses, the stage, and the CLI commands around them."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from bodypad.core.feature_catalog import FEATURES
from bodypad.pipeline.sensors import SensorTable
from bodypad.pipeline.values import FeatureTick, Tick
from bodypad.sim.scenario import read_scenario
from bodypad.stages.features import FeaturesStage
from bodypad.stages.truth import TruthPoseStage
from bodypad.transports import open_source

LEAN_TOL_DEG = 0.5  # sway on top of the scripted lean
SWIPE_DELAY_TOL_S = 0.1


def _tick(t_s: float) -> Tick:
    """A tick at `t_s` from a sensor table that has seen no sensor, so none is stale."""
    return Tick(t_s, (), SensorTable())


#: The demo scenarios start with the calibration routine (``prelude: calibration``); scripted times
#: below are from the end of it.
PRELUDE_S = read_scenario("calibration").scripted_s


def play(name: str, until_s: float):
    sim = open_source(f"sim://{name}?speed=max").simulation
    truth, features = TruthPoseStage(sim), FeaturesStage()
    frames = []
    for k in range(int(until_s * 200)):
        tick = features.process(truth.process(_tick(k / 200)))
        frames.append((tick.t_s, tick.features))
    return sim, frames


@pytest.fixture(scope="module")
def fps():
    return play("fps-demo", PRELUDE_S + 39.0)


def at(frames, t_s):
    return frames[int(round(t_s * 200))][1]


def test_scripted_leans_read_back_with_the_catalogue_signs(fps):
    _, frames = fps
    assert at(frames, PRELUDE_S + 12.5)["torso.lean_roll_deg"].value == pytest.approx(-20.0, abs=LEAN_TOL_DEG)  # left
    assert at(frames, PRELUDE_S + 16.5)["torso.lean_roll_deg"].value == pytest.approx(20.0, abs=LEAN_TOL_DEG)  # right
    assert at(frames, PRELUDE_S + 33.5)["torso.lean_pitch_deg"].value > 20.0  # crouching leans forward


def test_raised_hand_crouch_jump_and_walking_on_the_demo(fps):
    sim, frames = fps
    raise_ = next(e for e in sim.events if e.kind == "raise_hand")
    f = at(frames, raise_.t_active_s + 0.3)
    assert f["right_hand.raised"].value and f["right_hand.height_above_head_m"].value > 0.3
    assert f["right_hand.elevation_deg"].value == pytest.approx(165.0, abs=3.0)
    assert not at(frames, PRELUDE_S + 2.0)["right_hand.raised"].value
    assert at(frames, PRELUDE_S + 33.5)["body.crouch_deg"].value == pytest.approx(90.0, abs=2.0)
    jump = next(e for e in sim.events if e.kind == "jump")
    assert at(frames, jump.detail["t_apex_s"])["body.airborne"].value
    assert not any(fr["body.airborne"].value for t, fr in frames if PRELUDE_S < t < PRELUDE_S + 30)
    assert all(fr["gait.walking"].value for t, fr in frames if PRELUDE_S + 4.6 < t < PRELUDE_S + 9.0)
    assert not any(fr["gait.walking"].value for t, fr in frames if PRELUDE_S + 10.0 < t < PRELUDE_S + 24.0)
    assert at(frames, PRELUDE_S + 7.0)["gait.cadence_steps_min"].value == pytest.approx(110.0, abs=1.0)
    steps = sum(fr["left_leg.step"].value + fr["right_leg.step"].value for t, fr in frames)
    assert steps == sum(len(v) for v in sim.heel_strikes_s.values() if True) - \
        sum(int((np.asarray(v) >= PRELUDE_S + 39.0).sum()) for v in sim.heel_strikes_s.values())


def test_every_demo_swipe_is_one_event_in_its_direction_near_mid_sweep():
    sim, frames = play("slides-demo", PRELUDE_S + 16.0)
    found = [(t, name) for t, fr in frames for name in FEATURES
             if name.endswith(("swipe_left", "swipe_right")) and fr[name].value]
    swipes = [e for e in sim.events if e.kind == "swipe"]
    assert len(found) == len(swipes)
    for (t, name), e in zip(found, swipes, strict=True):
        assert name == f"{e.side}_hand.swipe_{e.detail['direction']}"
        assert abs(t - e.t_active_s) <= SWIPE_DELAY_TOL_S


def test_the_stage_returns_feature_ticks():
    stage = FeaturesStage()
    sim = open_source("sim://still?speed=max").simulation
    tick = stage.process(TruthPoseStage(sim).process(_tick(0.5)))
    assert isinstance(tick, FeatureTick) and tick.t_s == 0.5 and set(tick.features) == set(FEATURES)
    assert stage.status()["ticks"] == 1


def bodypad(*args: str, timeout: float = 120):
    return subprocess.run([sys.executable, "-m", "bodypad", *args], capture_output=True, text=True, timeout=timeout)


def test_bodypad_features_lists_the_catalogue():
    out = bodypad("features")
    assert out.returncode == 0
    lines = out.stdout.splitlines()
    assert [line.split()[0] for line in lines] == list(FEATURES)
    assert "deg" in lines[0] and "positive leaning right" in lines[0]



def test_demo_slides_plays_the_profile_to_log_lines():
    import json

    out = bodypad("demo", "slides", "--speed", "max", "--quiet")
    assert out.returncode == 0, out.stderr
    ops = [json.loads(line) for line in out.stdout.splitlines()]
    taps = [(o["op"], o["target"]) for o in ops if o["op"] in ("tap", "press")]
    assert taps == [("tap", "page_up"), ("tap", "page_up"), ("tap", "page_down"), ("tap", "page_down"),
                    ("tap", "b")]
