"""Hot reload: a changed profile is reloaded, a broken edit keeps the last good one, a switch releases all."""

import pytest

from bodypad.events import Neutral, Press
from bodypad.rules import LiveEngine, ProfileError, ProfileWatcher, make_frame
from tests.support.reload import write

GOOD = """\
bodypad_profile: 1
rules:
  - name: walk
    when: {feature: gait.walking}
    do: {key: w}
"""
OTHER_KEY = GOOD.replace("{key: w}", "{key: up}")
BROKEN = GOOD.replace("gait.walking", "gait.walkin")


def test_watcher_reports_changes_only(tmp_path):
    path = tmp_path / "p.yaml"
    write(path, GOOD)
    watcher = ProfileWatcher(path)
    first = watcher.profile
    assert watcher.check() is None
    assert watcher.check(force=True) is None  # same text: nothing to do
    write(path, GOOD + "# a comment\n", bump_ns=10**6)
    result = watcher.check()
    assert result.ok and result.message == f"reloaded {path} (1 rule)"
    assert watcher.profile is result.profile and watcher.profile is not first
    assert watcher.check() is None


def test_a_bad_edit_keeps_the_last_good_version_and_says_why(tmp_path):
    path = tmp_path / "p.yaml"
    write(path, GOOD)
    watcher = ProfileWatcher(path)
    good = watcher.profile
    write(path, BROKEN, bump_ns=10**6)
    result = watcher.check()
    assert not result.ok and result.profile is None
    assert result.message == (
        f"{path}:4: rules[0].when.feature: expected a feature name (`bodypad features` lists them), found "
        f"'gait.walkin' (did you mean 'gait.walking'?); keeping the last good version of {path}")
    assert [str(i) for i in result.issues] == [result.message.split("; keeping")[0]]
    assert watcher.profile is good
    assert watcher.check() is None  # reported once per edit
    write(path, GOOD, bump_ns=2 * 10**6)  # fixed again
    assert watcher.check().ok


def test_a_vanished_file_is_reported_once(tmp_path):
    path = tmp_path / "p.yaml"
    write(path, GOOD)
    watcher = ProfileWatcher(path)
    path.unlink()
    result = watcher.check()
    assert not result.ok
    assert result.message == (f"{path}: expected a profile file, found no such file: check the path; "
                              f"keeping the last good version of {path}")
    assert watcher.check() is None
    write(path, OTHER_KEY)
    assert watcher.check().ok


def test_a_bad_profile_at_start_is_an_error(tmp_path):
    path = tmp_path / "p.yaml"
    write(path, BROKEN)
    with pytest.raises(ProfileError):
        ProfileWatcher(path)
    with pytest.raises(ProfileError):
        LiveEngine(path)


def test_live_engine_switches_profiles_and_releases_everything(tmp_path):
    path = tmp_path / "p.yaml"
    write(path, GOOD)
    reports = []
    live = LiveEngine(path, check_every_s=0.5, on_report=reports.append)
    walking = make_frame({"gait.walking": True})
    assert live.update(make_frame({"gait.walking": False}), 0.0) == []
    assert live.update(walking, 0.1) == [Press("w", 0.1)]
    write(path, OTHER_KEY, bump_ns=10**6)
    assert live.update(walking, 0.2) == []  # not due before 0.5
    events = live.update(walking, 0.5)
    assert events == [Neutral(None, f"profile reloaded: {path}", 0.5)]
    assert reports == [f"reloaded {path} (1 rule)"]
    assert live.engine.held == []
    # the new profile starts disarmed: up is pressed after walking was seen false
    assert live.update(walking, 0.6) == []
    live.update(make_frame({"gait.walking": False}), 0.7)
    assert live.update(walking, 0.8) == [Press("up", 0.8)]
    # a broken edit: the old profile keeps running and holding, nothing is released
    write(path, BROKEN, bump_ns=2 * 10**6)
    assert live.update(walking, 1.0) == []
    assert live.engine.held == ["up"] and live.profile.rules[0].action.target == "up"
    assert len(reports) == 2 and reports[1].endswith(f"keeping the last good version of {path}")
    assert live.close(1.1) == [Neutral(None, "rules stopped", 1.1)]


def test_reload_keeps_the_recenter_count_per_engine(tmp_path):
    """A recenter before a reload stays done: the neutral posture lives in the features stage, which a
    reload does not touch; the new engine counts its own recenters from zero."""
    path = tmp_path / "p.yaml"
    write(path, GOOD.replace("rules:", "hotkeys: {f8: {recenter: true}}\nrules:"))
    live = LiveEngine(path)
    live.update(make_frame({"gait.walking": False, "torso.lean_roll_deg": 4.0}), 0.0)
    live.engine.hotkey("f8")
    before = live.engine
    write(path, OTHER_KEY, bump_ns=10**6)
    live.poll(1.0)
    assert before.recenters == 1 and live.engine is not before and live.engine.recenters == 0


def test_live_engine_checks_again_when_the_source_clock_goes_back(tmp_path):
    path = tmp_path / "p.yaml"
    write(path, GOOD)
    live = LiveEngine(path, check_every_s=1.0)
    live.update(make_frame({"gait.walking": False}), 100.0)
    write(path, OTHER_KEY, bump_ns=10**6)
    events = live.update(make_frame({"gait.walking": False}), 0.0)  # a replay started over
    assert events == [Neutral(None, f"profile reloaded: {path}", 0.0)]
