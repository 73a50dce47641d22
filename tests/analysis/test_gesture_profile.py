"""Learned gestures in profiles: ``gestures: {NAME: FILE}``, features ``gesture.NAME`` / ``gesture.NAME_distance``.

A wave of the right hand (three sweeps: left, right, left) is learned from 5 simulated examples (the
simulator's true joints, different seeds); new waves must be recognised and a single swipe, a
raised hand and a lean must not be.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from bodypad.analysis.track import PoseTrack
from bodypad.core.pose import Pose
from bodypad.events import Press, Tap
from bodypad.learned.gestures import (
    GestureFeatures,
    GestureModel,
    add_examples,
    dtw_distances,
    scripted_waves,
)
from bodypad.outputs import create_backend
from bodypad.pipeline import Pipeline
from bodypad.rules import load_profile
from bodypad.rules.errors import ProfileError
from bodypad.stages import build_stages
from bodypad.transports import open_source

IDLE = "{action: idle, duration_s: %s, blend_s: 0.6}"
WAVE = ["{action: swipe, hand: right, direction: left, swipe_s: %(s)s, duration_s: 1.1, blend_s: 0.5}",
        "{action: swipe, hand: right, direction: right, swipe_s: %(s)s, duration_s: 0.8, blend_s: 0.2}",
        "{action: swipe, hand: right, direction: left, swipe_s: %(s)s, duration_s: 0.8, blend_s: 0.2}"]
SWIPE = "{action: swipe, hand: right, direction: left, swipe_s: 0.33, duration_s: 1.5, blend_s: 0.5}"
RAISE = "{action: raise_hand, hand: right, duration_s: 2, blend_s: 0.6}"
LEAN = "{action: lean, direction: forward, angle_deg: 15, duration_s: 2, blend_s: 0.6}"


def scenario(path, steps):
    body = "\n".join(f"  - {s}" for s in ["{action: idle, duration_s: 1.5}", *steps, IDLE % 2])
    path.write_text(f"name: {path.stem}\nsteps:\n{body}\n")
    return path


def wave_steps(s):
    return [w % {"s": s} for w in WAVE]


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    """Five examples: run k (seed k) of a scenario with five waves at different tempos gives wave k."""
    tmp = tmp_path_factory.mktemp("wave")
    tempos = (0.28, 0.3, 0.33, 0.38, 0.42)
    path = scenario(tmp / "learn.yaml", [step for s in tempos for step in [*wave_steps(s), IDLE % 2]])
    model = GestureModel()
    for k in range(5):
        sim = open_source(f"sim://{path}?speed=max&seed={k + 1}").simulation
        a, b = scripted_waves(sim.events)[k]
        track = PoseTrack.from_truth(sim.truth(np.arange(a - 1.0, b + 1.0, 0.01)))
        add_examples(model, "wave", track, [(a - 0.6, b + 0.2)])
    return model.fit().save(tmp / "wave.npz")


def poses(sim, t_s, fresh=True):
    truth = sim.truth(t_s)
    for k, t in enumerate(t_s):
        yield Pose(t_s=float(t), joint_m=truth.joint_m[k], segment_quat=truth.segment_quat[k],
                   segment_fresh=np.full(14, fresh), segment_rate_rad_s=np.zeros((14, 3)), calibrated=True)


def test_features_recognise_a_new_wave_and_reject_other_moves(tmp_path, model_file):
    path = scenario(tmp_path / "new.yaml", [*wave_steps(0.36), IDLE % 2, SWIPE, IDLE % 2, RAISE, IDLE % 2])
    sim = open_source(f"sim://{path}?speed=max&seed=9").simulation
    (start, end), = scripted_waves(sim.events)
    feats = GestureFeatures({"wave": model_file})
    t = np.arange(0.0, 15.0, 0.01)  # the pipeline's rate, not the model's 20 Hz
    hits, distance = [], {}
    for pose in poses(sim, t):
        frame = feats.update(pose)
        if frame["gesture.wave"].value:
            hits.append(pose.t_s)
        if frame["gesture.wave_distance"].fresh:
            distance[round(pose.t_s, 2)] = frame["gesture.wave_distance"].value
    assert len(hits) == 1 and start <= hits[0] <= end + 1.0, (hits, start, end)
    assert min(distance.values()) <= 1.0
    # every window well away from the wave (a swipe, a raised hand, idling) is beyond the threshold
    assert all(d > 1.0 for tt, d in distance.items() if tt > end + 2.5)
    assert feats.cost_ms()["count"] == len(t)


def test_untrusted_poses_make_the_features_stale(model_file, tmp_path):
    path = scenario(tmp_path / "w.yaml", wave_steps(0.3))
    sim = open_source(f"sim://{path}?speed=max&seed=3").simulation
    feats = GestureFeatures({"wave": model_file})
    t = np.arange(0.0, 4.0, 0.01)
    frames = [feats.update(p) for p in poses(sim, t)]
    assert not frames[0]["gesture.wave"].fresh and frames[-1]["gesture.wave_distance"].fresh
    stale = next(poses(sim, np.array([4.01]), fresh=False))
    assert not feats.update(stale)["gesture.wave_distance"].fresh  # a stale sensor empties the window
    broken = next(poses(sim, np.array([4.02])))
    broken.joint_m[:] = np.nan
    frame = feats.update(broken)  # impossible values: no crash, no event, stale
    assert frame["gesture.wave"] == (0, False)
    after = [feats.update(p) for p in poses(sim, np.arange(4.03, 7.5, 0.01))]
    assert not after[10]["gesture.wave_distance"].fresh  # refilling the window takes its length
    assert after[-1]["gesture.wave_distance"].fresh


def profile_text(gestures: str, feature: str = "gesture.wave", extra: str = "") -> str:
    return (f"bodypad_profile: 1\n{gestures}\nrules:\n  - name: wave\n    when: {{feature: {feature}{extra}}}\n"
            "    do: {key: f5}\n")


def test_profile_validates_the_gesture_file_and_names(tmp_path, model_file):
    (tmp_path / "models").mkdir()
    (tmp_path / "models" / "wave.npz").write_bytes(model_file.read_bytes())
    good = tmp_path / "good.yaml"
    good.write_text(profile_text("gestures: {wave: models/wave.npz}"))  # relative to the profile's folder
    profile = load_profile(good)
    assert profile.gestures == {"wave": str((tmp_path / "models" / "wave.npz").resolve())}
    assert profile.features == {"gesture.wave"}
    near = tmp_path / "near.yaml"
    near.write_text(profile_text("gestures: {wave: models/wave.npz}", "gesture.wave_distance", ", below: 0.8"))
    assert load_profile(near).features == {"gesture.wave_distance"}
    (tmp_path / "junk.npz").write_bytes(b"junk")
    cases = [
        (profile_text("gestures: {wave: nowhere.npz}"), "gestures.wave", "no such file"),
        (profile_text("gestures: {wave: junk.npz}"), "gestures.wave", "not a bodypad gesture model"),
        (profile_text("gestures: {wav: models/wave.npz}", "gesture.wav"), "gestures.wav", "did you mean 'wave'"),
        (profile_text("gestures: {wave: models/wave.npz}", "gesture.circle"), "rules[0].when.feature",
         "declare the learned gesture at the top: gestures: {circle: FILE.npz}"),
        (profile_text("gestures: {wave: models/wave.npz}", "gesture.wav"), "rules[0].when.feature",
         "did you mean the declared gesture.wave?"),
        (profile_text("", "gesture.wave"), "rules[0].when.feature", "declare the learned gesture"),
        (profile_text("gestures: {wave: models/wave.npz}", "gesture.wave", ", above: 1"), "rules[0].when.above",
         "is a event"),
        (profile_text("gestures: [wave]"), "gestures", "a mapping of gesture name to model file"),
    ]
    for k, (text, where, needle) in enumerate(cases):
        path = tmp_path / f"bad{k}.yaml"
        path.write_text(text)
        with pytest.raises(ProfileError) as info:
            load_profile(path)
        message = str(info.value)
        assert where in message and needle in message, (k, message)
    out = subprocess.run([sys.executable, "-m", "bodypad", "validate", str(good), str(tmp_path / "bad0.yaml")],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "good.yaml: valid" in out.stdout + out.stderr
    assert "Traceback" not in out.stderr


def test_profile_run_taps_on_learned_gesture(tmp_path, model_file):
    profile = tmp_path / "wave.yaml"
    profile.write_text(profile_text(f"gestures: {{wave: {model_file}}}"))
    steps = [*wave_steps(0.27), IDLE % 2, SWIPE, IDLE % 2, LEAN, IDLE % 2, *wave_steps(0.34)]
    path = scenario(tmp_path / "play.yaml", steps)
    source = open_source(f"sim://{path}?speed=max&seed=21&rate_hz=100&duration_s=end")
    stages = build_stages(source, str(profile), None, truth_skeleton=True, backend=create_backend("record"))

    class Log:
        name = "log"
        events: list = []

        def process(self, value):
            self.events += value
            return value

        def close(self):
            pass

    log = Log()
    by_name = {stage.name: stage for stage in stages}
    assert by_name["features"].layout is by_name["rules"].engine.layout  # the rules read the frame by slot
    stages.insert(len(stages) - 1, log)
    summary = Pipeline(source, stages).run().as_dict()
    taps = [e.t_s for e in log.events if isinstance(e, Press | Tap) and e.target == "f5"]
    expected = scripted_waves(source.simulation.events)
    assert len(expected) == 2
    assert len(taps) == 2 and all(a <= t <= b + 1.0 for t, (a, b) in zip(taps, expected, strict=True)), taps
    assert summary["stages"]["features"]["gestures"]["detections"] == 2


def test_batched_dtw_matches_a_slow_reference():
    def slow(a, b):  # the textbook recurrence, cell by cell (Sakoe & Chiba 1978), same band rule
        na, nb = len(a), len(b)
        w = max(abs(na - nb), max(na, nb) // 4, 1)
        acc = np.full((na + 1, nb + 1), np.inf)
        acc[0, 0] = 0.0
        for i in range(1, na + 1):
            for j in range(max(1, i - w), min(nb, i + w) + 1):
                acc[i, j] = np.linalg.norm(a[i - 1] - b[j - 1]) + min(acc[i - 1, j], acc[i - 1, j - 1], acc[i, j - 1])
        return acc[na, nb] / (na + nb)

    rng = np.random.default_rng(4)
    for _ in range(20):
        a = rng.normal(size=(rng.integers(1, 30), 3))
        bs = [rng.normal(size=(rng.integers(1, 30), 3)) for _ in range(3)]
        np.testing.assert_allclose(dtw_distances(a, bs), [slow(a, b) for b in bs], rtol=1e-12)
