"""Learned gestures: 5 simulated examples, then recognition in a new run among distractor movements."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.analysis.errors import AnalysisError
from bodypad.learned.gestures import GestureDetector, GestureModel, dtw_distance, pose_features
from bodypad.transports import open_source

SWIPE = "{{action: swipe, hand: right, direction: left, swipe_s: {s}, duration_s: 1.2}}"
DISTRACTORS = ["{action: raise_hand, hand: right, duration_s: 1.5}",
               "{action: swipe, hand: left, direction: right, duration_s: 1.2}",
               "{action: lean, direction: forward, angle_deg: 20, duration_s: 2}",
               "{action: twist, angle_deg: 30, duration_s: 2}",
               "{action: walk_in_place, duration_s: 3}"]


def scenario(path, steps):
    body = "\n".join(f"  - {s}" for s in ["{action: idle, duration_s: 1.0}", *steps])
    path.write_text(f"name: {path.stem}\nsteps:\n{body}\n  - {{action: idle, duration_s: .inf}}\n")
    return path


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    steps = []
    for s in (0.30, 0.35, 0.40, 0.33, 0.45):
        steps += [SWIPE.format(s=s), "{action: idle, duration_s: 1.0}"]
    path = scenario(tmp_path_factory.mktemp("g") / "train.yaml", steps)
    sim = open_source(f"sim://{path}?speed=max&seed=1").simulation
    m = GestureModel()
    for e in (e for e in sim.events if e.kind == "swipe"):
        m.add_example("swipe", pose_features(sim.truth(np.arange(e.t_start_s - 0.15, e.t_end_s + 0.15, 0.05)).joint_m))
    return m.fit()


def test_dtw_basics():
    t = np.linspace(0, 1, 30)[:, None]
    a = np.sin(6 * t)
    warped = np.sin(6 * np.linspace(0, 1, 40)[:, None] ** 1.3)
    assert dtw_distance(a, a) == 0.0
    assert dtw_distance(a, warped) < 0.3 * dtw_distance(a, np.cos(6 * t))


def test_recognised_in_a_new_run_without_false_triggers(tmp_path, model):
    steps = []
    for k, s in enumerate((0.32, 0.38, 0.42, 0.36, 0.30)):
        steps += [SWIPE.format(s=s), "{action: idle, duration_s: 1.0}", DISTRACTORS[k],
                  "{action: idle, duration_s: 1.0}"]
    path = scenario(tmp_path / "test.yaml", steps)
    sim = open_source(f"sim://{path}?speed=max&seed=2").simulation
    end = max(e.t_end_s for e in sim.events if np.isfinite(e.t_end_s)) + 1.0
    t = np.arange(0.0, end, 0.05)
    features = pose_features(sim.truth(t).joint_m)
    detector = GestureDetector(model)
    hits = [h for k in range(len(t)) if (h := detector.push(t[k], features[k])) is not None]
    swipes = [e for e in sim.events if e.kind == "swipe" and e.side == "right"]
    matched = [any(e.t_start_s <= h.t_s <= e.t_end_s + 0.8 for h in hits) for e in swipes]
    assert sum(matched) == 5  # reported: 5/5 recognised
    false = [h for h in hits if not any(e.t_start_s <= h.t_s <= e.t_end_s + 0.8 for e in swipes)]
    assert false == []  # reported: 0 false triggers over 5 distractor movements


def test_save_load_round_trip(tmp_path, model):
    back = GestureModel.load(model.save(tmp_path / "g.npz"))
    assert back.thresholds == model.thresholds
    assert all(np.array_equal(a, b) for a, b in zip(back.examples["swipe"], model.examples["swipe"], strict=True))
    window = model.examples["swipe"][0]
    assert back.classify(window) == model.classify(window)
    assert model.classify(window)[0] == "swipe"
    assert model.classify(np.zeros_like(window))[0] is None


def test_errors(tmp_path):
    with pytest.raises(AnalysisError, match="no gesture examples"):
        GestureModel().fit()
    with pytest.raises(AnalysisError, match="at least 3 frames"):
        GestureModel().add_example("x", np.zeros((2, 12)))
    bad = tmp_path / "x.npz"
    np.savez(bad, a=np.zeros(2))
    with pytest.raises(AnalysisError, match="gesture model"):
        GestureModel.load(bad)
