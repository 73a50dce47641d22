"""The rules stage in a pipeline, and finding the shipped profiles."""

import pytest

from bodypad.errors import UsageError
from bodypad.events import Neutral, Press
from bodypad.pipeline.values import HOTKEY, TOGGLE_PAUSE, FeatureTick, Request
from bodypad.rules import SHIPPED, RulesStage, load_profile, make_frame, shipped_profile


def test_stage_runs_a_profile_file_and_always_returns_a_list(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("bodypad_profile: 1\nhotkeys: {f9: {pause: toggle}}\n"
                    "rules:\n  - {name: walk, when: {feature: gait.walking}, do: {key: w}}\n")
    stage = RulesStage(path)
    assert stage.name == "rules"
    assert stage.process(FeatureTick(0.0, make_frame({"gait.walking": False}))) == []
    assert stage.process(FeatureTick(0.1, make_frame({"gait.walking": True}))) == [Press("w", 0.1)]
    assert stage.state()["held"] == ["w"]
    assert stage.engine.summary() == "profile p: holding w"
    assert stage.engine.hotkey("f9", stage.t_s) == [Neutral(("w",), "rule 'walk': paused", 0.1)]
    assert stage.engine.summary() == "profile p PAUSED: holding nothing"
    stage.handle_request(Request(HOTKEY, "F9"))  # a desktop hotkey through the pipeline: applied at the next tick
    assert stage.engine.paused
    assert stage.process(FeatureTick(0.2, make_frame({"gait.walking": False}))) == []
    assert not stage.engine.paused
    assert stage.process(FeatureTick(0.3, make_frame({"gait.walking": True}))) == [Press("w", 0.3)]
    stage.handle_request(Request(TOGGLE_PAUSE))  # the console's p: the pause's releases go out with the next tick
    assert stage.process(FeatureTick(0.4, make_frame({"gait.walking": True}))) == [
        Neutral(("w",), "rule 'walk': paused", 0.4)]
    stage.handle_request(Request("something else"))  # requests for other stages are ignored
    assert stage.process(FeatureTick(0.5, make_frame({"gait.walking": True}))) == [] and stage.engine.paused
    stage.handle_request(Request(TOGGLE_PAUSE))
    assert stage.process(FeatureTick(0.6, make_frame({"gait.walking": True}))) == [] and not stage.engine.paused
    stage.close()
    assert stage.engine.held == []


def test_stage_with_a_fixed_profile():
    stage = RulesStage(load_profile(shipped_profile("fps")))
    assert stage.live is None
    assert stage.process(FeatureTick(0.0, {})) == []
    assert "7 stale" not in stage.engine.summary() and "8 stale" in stage.engine.summary()


def test_shipped_profiles_are_found_by_name():
    for name in SHIPPED:
        assert shipped_profile(name).name == f"{name}.yaml"
        assert shipped_profile(f"{name}.yaml") == shipped_profile(name)
    with pytest.raises(UsageError) as info:
        shipped_profile("racing")
    assert str(info.value) == ("no shipped profile called 'racing' (shipped: fps, flight, powerpoint); "
                               "give a path to a .yaml file instead")
