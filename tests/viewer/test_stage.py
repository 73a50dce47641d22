"""ViewerFeed observing a pipeline: the tick's pose and features, ~60 frames/s, optional fields, never held up
by a browser."""

import json
import urllib.request

import numpy as np
import pytest

from bodypad.pipeline import Pipeline
from bodypad.pipeline.values import FeatureTick, TickValues
from bodypad.rules.frame import Feature
from bodypad.stages import Run
from bodypad.transports import open_source
from bodypad.viewer import ViewerFeed
from tests.support.viewer import TruthPoseStage, make_pose, open_stream


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_shows_the_latest_pose_of_a_tick_with_its_features(server):
    feed = ViewerFeed(server)
    raw, corrected = make_pose(), make_pose()
    corrected.joint_m[:] += 0.5  # the correction stage's pose comes after the skeleton's: it is the one shown
    features = FeatureTick(raw.t_s, {"torso.lean_roll_deg": Feature(3.0, True)})
    feed.observe(TickValues({"skeleton": raw, "correction": corrected, "features": features, "rules": []}))
    data = json.loads(server.latest_json())
    assert data["features"]["torso.lean_roll_deg"]["value"] == 3.0
    np.testing.assert_allclose(data["joints"], corrected.joint_m, atol=6e-6)
    feed._next_publish_s = -1.0
    feed.observe(TickValues({"fusion": "orientations, no pose yet"}))
    assert feed.published == 1 and server.published == 1


def test_publishes_at_most_sixty_frames_per_second(server):
    clock = FakeClock()
    stage = ViewerFeed(server, clock=clock)
    pose = make_pose()
    for _ in range(2000):  # 2 s of 1 kHz ticks
        stage.show(pose)
        clock.t += 0.001
    assert 118 <= stage.published <= 121 and server.published == stage.published
    assert stage.skipped == 2000 - stage.published


def test_published_fields_stick_until_replaced(server):
    stage = ViewerFeed(server)
    stage.publish(calibration="stand still", thresholds={"torso.lean_roll_deg": [15]},
                  features={"torso.lean_roll_deg": (20.0, True)})
    stage.show(make_pose())
    data = json.loads(server.latest_json())
    assert data["calibration"]["text"] == "stand still"
    assert data["features"]["torso.lean_roll_deg"]["thresholds"] == [15]
    stage.publish(calibration=None)
    stage._next_publish_s = -1.0
    stage.show(make_pose())
    data = json.loads(server.latest_json())
    assert "calibration" not in data and "features" in data
    with pytest.raises(TypeError, match="unknown viewer field"):
        stage.publish(colour="red")


class RulesLike:
    """Stands where the rules stage will be: a stage with a ``state()``."""

    name = "rules"

    def __init__(self):
        self.calls = 0

    def process(self, value):
        return value

    def state(self):
        self.calls += 1
        return {"profile": "fps", "held": ["key:w"], "rules": [{"name": "walk", "armed": True, "firing": True,
                                                                "held": ["key:w"], "target": "key:w"}]}

    def close(self):
        pass


def test_attached_feed_shows_sensor_status_and_rule_states(server):
    source = open_source("sim://fps-demo?speed=max&duration_s=1.5")
    rules = RulesLike()
    viewer = ViewerFeed(server, run=Run(rules=rules), status_every_s=0.0)  # type: ignore[arg-type]
    pipeline = Pipeline(source, [TruthPoseStage(source.simulation), rules], observers=[viewer])
    viewer.attach(pipeline)
    pipeline.run()
    data = json.loads(server.latest_json())
    assert [row["name"] for row in data["sensors"]][:2] == ["chest", "head"]
    assert data["sensors"][0]["rate_hz"] > 0 and data["sensors"][0]["battery_pct"] is not None
    assert data["rules"]["rules"][0]["firing"] is True and rules.calls == viewer.published
    assert pipeline.status()["stages"]["viewer"]["published"] == viewer.published


def run_fast_pipeline(server, seconds=1.5):
    """sim:// as fast as it can go, truth poses -> viewer, for `seconds` of wall time; (summary, stage)."""
    source = open_source("sim://fps-demo?speed=max")
    viewer = ViewerFeed(server)
    viewer.publish(calibration={"text": "x" * 20000})  # large frames fill a stuck stream's buffers at once
    pipeline = Pipeline(source, [TruthPoseStage(source.simulation)], observers=[viewer])
    viewer.attach(pipeline)
    return pipeline.run(duration_s=seconds).as_dict(), viewer


def test_a_stuck_browser_cannot_make_the_pipeline_wait(server):
    """A stream that reads nothing: the pipeline runs as fast as with no browser, the stage stays cheap.

    Throughput is compared best of two runs each, interleaved, so load elsewhere on the machine
    does not decide the result.
    """
    baseline, stuck_runs = [], []
    for _ in range(2):
        baseline.append(run_fast_pipeline(server, 1.0)[0]["source_s"])
        stuck = open_stream(server.port, rcvbuf=2048)
        try:
            summary, viewer = run_fast_pipeline(server, 1.0)
            client = server.status()["clients"][-1]  # the newest: this run's stuck stream
        finally:
            stuck.close()
        stuck_runs.append(summary["source_s"])
        latency = summary["latency"]["viewer"]
        assert viewer.published >= 20  # frames kept being published ...
        assert client["sent"] <= 3 and client["behind"] >= viewer.published - 4  # ... while the stream was stuck
        assert latency["p99_ms"] < 1.0 and latency["max_ms"] < 50.0, latency
    assert max(stuck_runs) >= 0.8 * max(baseline), (stuck_runs, baseline)


def test_frame_json_matches_the_pipeline_pose(server):
    source = open_source("sim://fps-demo?speed=max&duration_s=1")
    truth = TruthPoseStage(source.simulation)
    viewer = ViewerFeed(server)
    Pipeline(source, [truth], observers=[viewer]).run()
    data = json.loads(urllib.request.urlopen(server.url + "frame.json", timeout=5).read())
    pose = truth.pose_at(data["t_s"])
    assert data["id"] == viewer.last_frame_id
    np.testing.assert_allclose(data["joints"], pose.joint_m, atol=6e-6)


def test_feed_of_a_profile_run_shows_real_features_and_rule_states(server):
    """With the real features, rules and output stages (profile fps, dry-run output) after the pose."""
    from bodypad.stages import build_run

    source = open_source("sim://fps-demo?speed=max")
    run = build_run(source, "fps", "record", truth_skeleton=True)
    viewer = ViewerFeed(server, run=run)
    pipeline = Pipeline(source, run.stages(), observers=[viewer])
    viewer.attach(pipeline)
    pipeline.run(duration_s=1.5)
    data = json.loads(server.latest_json())
    assert data["rules"]["profile"] and data["rules"]["rules"]
    assert {"name", "armed", "firing", "held"} <= set(data["rules"]["rules"][0])
    assert data["features"] and all({"value", "fresh", "unit"} <= set(f) for f in data["features"].values())
    assert [s.name for s in pipeline.stages] == ["truth", "features", "rules", "output"]
