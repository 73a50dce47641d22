"""The skeleton stage behind the real fusion stage on a simulated body with randomly mounted sensors:
calibration recovers the mounting, the model walks, the support foot stays planted, walking stops."""

import numpy as np
import pytest

from bodypad.core import quat as Q
from bodypad.core.calibration import calibrate_offline, mount_problem, yaw_quat
from bodypad.pipeline import Pipeline
from bodypad.stages.fusion import FusionStage
from bodypad.stages.skeleton import SkeletonStage
from bodypad.transports import open_source
from tests.support.stages import Keep

#: Stated accuracy of the recovered mounting (sensor -> segment), degrees.
MOUNT_TOLERANCE_DEG = 5.0

SCENARIO = """\
name: calibrate-then-walk
steps:
  - {action: idle, duration_s: 2}
  - {action: n_pose, duration_s: 4, blend_s: 1.0}
  - {action: t_pose, duration_s: 4, blend_s: 1.5}
  - {action: n_pose, duration_s: 3, blend_s: 1.5}
  - {action: walk, cadence_spm: 100, duration_s: 5, blend_s: 0.5}
  - {action: idle, duration_s: 3, blend_s: 0.8}
  - {action: walk, cadence_spm: 110, duration_s: 6, blend_s: 0.5}
  - {action: idle, duration_s: .inf, blend_s: 0.5}
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("scn") / "calwalk.yaml"
    path.write_text(SCENARIO)
    source = open_source(f"sim://{path}?speed=max&duration_s=30&mount=random&seed=3&rate_hz=100")
    stage, keep = SkeletonStage(), Keep()
    stage.calibrate()
    summary = Pipeline(source, [FusionStage(), stage, keep]).run()
    return source, stage, keep.values, summary


def test_calibration_recovers_random_mounting(run):
    source, stage, _, summary = run
    assert stage.calibration_state == "calibrated", stage.calibration_message
    cal = stage.calibration
    true = source.simulation.mount_quat
    errors = {s.segment: float(np.degrees(Q.angle_between(s.mount_quat, true[i]))) for i, s in cal.sensors.items()}
    assert len(errors) == 10
    assert max(errors.values()) < MOUNT_TOLERANCE_DEG, errors
    st = summary.status["stages"]["skeleton"]
    assert st["calibration"]["state"] == "calibrated" and st["calibration"]["heading_unresolved"] == []


def test_pose_matches_truth_and_the_model_walks(run):
    source, _, poses, _ = run
    poses = [p for p in poses if p.calibrated]
    t = np.array([p.t_s for p in poses])
    joints = np.array([p.joint_m for p in poses])
    truth = source.simulation.truth(t)
    rel_err = np.linalg.norm((joints - joints[:, :1]) - (truth.joint_m - truth.joint_m[:, :1]), axis=-1)
    assert rel_err.mean() < 0.02 and rel_err.max() < 0.06
    walked_true = truth.pelvis_m[-1, 0] - truth.pelvis_m[0, 0]
    walked = joints[-1, 0, 0] - joints[0, 0, 0]
    assert walked_true > 4.0 and abs(walked - walked_true) < 0.25 * walked_true
    # no jumps: the pelvis moves smoothly, including at every support switch
    step = np.linalg.norm(np.diff(joints[:, 0], axis=0), axis=1)
    assert step.max() < 0.03
    # the support ankle stays planted while it supports
    support = [p.gait.support for p in poses]
    for k in range(1, len(poses)):
        if support[k] == support[k - 1]:
            ankle = 11 if support[k] == "left" else 14
            assert np.linalg.norm(joints[k, ankle, :2] - joints[k - 1, ankle, :2]) < 1e-9


def test_steps_detected_and_walking_stops_within_one_step(run):
    source, _, poses, _ = run
    poses = [p for p in poses if p.calibrated]
    found = sorted(t for p in poses for leg in (p.gait.left, p.gait.right) for t in leg.heel_strikes_s)
    truth = np.sort(np.concatenate(list(source.simulation.heel_strikes_s.values())))
    truth = truth[truth > poses[0].t_s + 1.0]
    matched = [np.min(np.abs(np.array(found) - h)) for h in truth]
    assert np.median(matched) < 0.12 and sum(m < 0.15 for m in matched) >= len(truth) - 1
    walking_t = [p.t_s for p in poses if p.gait.walking]
    assert walking_t and walking_t[-1] - truth[-1] < 1.0 / (110 / 60)


def test_recenter_turns_the_body_to_face_x(run):
    source, stage, poses, _ = run
    from bodypad.pipeline.values import Orientations

    sensor_q = source.simulation.truth(np.array([29.0])).sensor_quat[0]
    last_q = {i: Q.normalize(np.array(q)) for i, q in enumerate(sensor_q)}
    # the same body turned by 40° about the vertical in every sensor's world
    turned = {i: Q.multiply(yaw_quat(np.radians(40)), q) for i, q in last_q.items()}
    cal = stage.calibration
    s2 = SkeletonStage(calibration=cal)
    pose = s2.process(Orientations(0.0, turned, frozenset(turned)))
    s2.recenter()
    after = s2.process(Orientations(0.01, turned, frozenset(turned)))
    from bodypad.core.calibration import heading_rad
    assert abs(np.degrees(heading_rad(after.segment_quat[0]))) < 1.0
    assert pose is not None and s2.status()["calibration"]["recenter_yaw_deg"] != 0.0


def test_offline_calibration_of_a_recording_and_mount_messages():
    rng = np.random.default_rng(0)
    mount = Q.normalize(rng.normal(size=4))
    yaw = 0.7
    t = np.arange(0, 12, 0.01)
    # N-pose from 0-6 s, then the left arm rises sideways (about +x) to 90° and stays
    angle = np.clip((t - 6.0) / 2.0, 0, 1) * np.pi / 2
    seg = Q.from_axis_angle([1.0, 0, 0], angle)
    q_s = Q.multiply(Q.multiply(yaw_quat(yaw), seg), mount)
    proc = calibrate_offline(t, {2: q_s}, {2: "left_upper_arm"})
    assert proc.state == "done"
    got = proc.result.sensors[2]
    assert np.degrees(Q.angle_between(got.mount_quat, mount)) < 0.5
    assert abs(got.world_yaw_rad - yaw) < 0.01
    upside_down = Q.from_axis_angle([1.0, 0, 0], np.pi)
    assert mount_problem("left_forearm", upside_down).startswith("left forearm sensor appears upside down")
    assert "on its side" in mount_problem("chest", Q.from_axis_angle([0, 1.0, 0], np.pi / 2))
    assert mount_problem("chest", Q.identity()) is None
