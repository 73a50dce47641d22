"""`bodypad run --correction MODEL`: the learned correction inside the real pipeline, and its user errors.

The biased setup: the body configuration the run is given has upper arms 8 % too long and shins 5 %
too short for the simulated body. A correction trained for that configuration (inputs: the truth's
segment orientations posed on the wrong lengths; targets: the true joints) is put behind the real
fusion and skeleton stages on a simulated run the model never saw.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from bodypad.core.skeleton import Skeleton
from bodypad.learned.correction import train_correction
from bodypad.outputs import create_backend
from bodypad.pipeline import Pipeline
from bodypad.stages import build_stages
from bodypad.stages.correction import CorrectionStage
from bodypad.transports import open_source

BODYPAD = [sys.executable, "-m", "bodypad"]
TRUE_BODY = Skeleton.from_height(1.75)
UPPER_ARM_M = TRUE_BODY.lengths_m["upper_arm_m"] * 1.08
SHIN_M = TRUE_BODY.lengths_m["shin_m"] * 0.95
WRONG_BODY = Skeleton.from_height(1.75, upper_arm_m=UPPER_ARM_M, shin_m=SHIN_M)


def bodypad(*args, timeout=60):
    return subprocess.run([*BODYPAD, *args], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """(wrong body configuration file, correction model file trained for it)."""
    tmp = tmp_path_factory.mktemp("correction")
    body = tmp / "wrong-body.yaml"
    body.write_text(f"version: 1\nheight_m: 1.75\nlengths_m: {{upper_arm_m: {UPPER_ARM_M:.6f}, "
                    f"shin_m: {SHIN_M:.6f}}}\n")
    truth = open_source("sim://tour?speed=max").simulation.truth(np.arange(0.0, 36.0, 0.05))
    x = WRONG_BODY.forward_kinematics(truth.pelvis_m, truth.segment_quat)
    model, report = train_correction(x, truth.joint_m, skeleton=WRONG_BODY, hidden=32, epochs=300, patience=20)
    assert not report.identity_fallback
    return body, model.save(tmp / "model.npz")


class Keep:
    """Keeps the poses passing at its place in the pipeline."""

    def __init__(self, name):
        self.name = name
        self.poses = []

    def process(self, value):
        if getattr(value, "calibrated", False):
            self.poses.append(value)
        return value

    def close(self):
        pass


def test_run_with_a_correction_changes_the_poses_the_features_see(files):
    body, model = files
    source = open_source("sim://fps-demo?speed=max&duration_s=32&seed=5&rate_hz=100")
    stages = build_stages(source, "fps", None, body=body, correction=model, backend=create_backend("record"))
    names = [s.name for s in stages]
    assert names[:4] == ["fusion", "skeleton", "correction", "features"]
    raw, seen = Keep("raw"), Keep("seen")
    stages.insert(names.index("correction"), raw)
    stages.insert(names.index("features") + 1, seen)  # right before the features stage
    summary = Pipeline(source, stages).run().as_dict()
    assert len(seen.poses) == len(raw.poses) > 500  # calibrated by the scenario's routine, then ~12 s of play
    before = np.array([p.joint_m for p in raw.poses])
    after = np.array([p.joint_m for p in seen.poses])
    t = np.array([p.t_s for p in seen.poses])
    assert np.abs(after - before).max() > 0.01  # the features get the corrected joints, not the raw ones
    truth = source.simulation.truth(t).joint_m

    def error_m(joints):  # RMS 3-D joint error relative to the pelvis (the correction leaves the pelvis put)
        return float(np.sqrt(np.mean(np.sum(((joints - joints[:, :1]) - (truth - truth[:, :1])) ** 2, axis=-1))))

    assert error_m(after) < 0.9 * error_m(before), (error_m(before), error_m(after))
    assert summary["latency"]["correction"]["count"] > 0  # its cost per tick, as for every stage
    assert summary["stages"]["correction"]["frames"] > 0


def test_cli_run_with_correction_reports_its_cost(files, tmp_path):
    body, model = files
    summary_path = tmp_path / "summary.json"
    out = bodypad("run", "sim://still?speed=max", "--duration", "1", "--body", str(body), "--correction",
                  str(model), "--quiet", "--summary", str(summary_path))
    assert out.returncode == 0, out.stderr
    summary = json.loads(summary_path.read_text())
    assert summary["latency"]["correction"]["count"] > 0
    assert summary["stages"]["correction"]["model"] == str(model)


def _garbage(tmp_path):
    path = tmp_path / "garbage.npz"
    path.write_bytes(b"PK\x03\x04 not really a zip")
    return path


def _gesture_model(tmp_path):
    path = tmp_path / "gestures.npz"
    from bodypad.learned.gestures import GestureModel

    m = GestureModel()
    m.add_example("x", np.random.default_rng(0).normal(size=(10, 12)))
    m.add_example("x", np.random.default_rng(1).normal(size=(10, 12)))
    return m.fit().save(path)


@pytest.mark.parametrize("make, extra, needle", [
    (lambda tmp: tmp / "missing.npz", [], "no such file"),
    (_garbage, [], "not a bodypad correction model"),
    (_gesture_model, [], "not a version-1 bodypad correction model"),
    (None, [], "trained for another body"),  # the model from `files`, run without the --body it was trained for
])
def test_correction_user_errors_are_one_line(files, tmp_path, make, extra, needle):
    model = files[1] if make is None else make(tmp_path)
    out = bodypad("run", "sim://still?speed=max", "--duration", "1", "--correction", str(model), *extra)
    assert out.returncode != 0
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], out.stderr
    assert "train-correction" in lines[0] and "Traceback" not in out.stderr


def test_the_stage_corrects_the_joints_and_keeps_the_rest_of_the_pose(files):
    from bodypad.core.pose import Pose

    body, model = files
    stage = CorrectionStage.from_file(model, WRONG_BODY)
    truth = open_source("sim://tour?speed=max").simulation.truth(np.array([3.0]))
    quat = truth.segment_quat[0]
    posed = WRONG_BODY.forward_kinematics(truth.pelvis_m, truth.segment_quat)[0]
    pose = Pose(3.0, posed, quat, np.ones(14, dtype=bool), np.zeros((14, 3)), calibrated=True)
    out = stage.process(pose)
    assert out is not pose and out.segment_quat is quat and out.t_s == 3.0 and out.calibrated
    # closer to the true joints than the wrongly sized body put them
    assert np.abs(out.joint_m - truth.joint_m[0]).max() < np.abs(posed - truth.joint_m[0]).max()
    assert stage.cost_ms()["count"] == 1
