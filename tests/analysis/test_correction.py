"""The correction network (paper Algorithm 1) on a biased simulated setup against ground truth."""

from __future__ import annotations

import time

import numpy as np
import pytest

from bodypad.analysis.errors import AnalysisError, CorrectionModelError
from bodypad.core.pose import Pose
from bodypad.core.skeleton import Skeleton
from bodypad.learned.correction import CorrectionModel, from_local, to_local, train_correction
from bodypad.stages.correction import CorrectionStage
from bodypad.transports import open_source
from tests.support.correction import TRUE_BODY, biased


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=-1))))


@pytest.fixture(scope="module")
def scenes():
    """(biased joints, true joints) per scenario at 20 Hz."""
    out = {}
    for name, seconds in (("tour", 36.0), ("fps-demo", 20.0), ("flight-demo", 20.0), ("slides-demo", 15.0)):
        truth = open_source(f"sim://{name}?speed=max").simulation.truth(np.arange(0.0, seconds, 0.05))
        out[name] = (biased(truth), truth.joint_m)
    return out


@pytest.fixture(scope="module")
def trained(scenes):
    x = np.concatenate([scenes[n][0] for n in ("tour", "fps-demo", "flight-demo")])
    y = np.concatenate([scenes[n][1] for n in ("tour", "fps-demo", "flight-demo")])
    return train_correction(x, y, skeleton=TRUE_BODY, hidden=48, epochs=400, patience=25, seed=1)


def test_local_frame_round_trip(scenes):
    joints = scenes["tour"][1]
    local, frame = to_local(joints)
    np.testing.assert_allclose(from_local(local, frame, joints[:, 0]), joints, atol=1e-12)


def test_correction_reduces_held_out_error(scenes, trained):
    model, report = trained
    assert not report.identity_fallback
    assert report.best_epoch <= report.epochs <= 400  # the best epoch is the one kept
    assert report.factor > 3.0, report.as_dict()
    x, y = scenes["slides-demo"]  # a scenario never seen in training
    before, after = rmse(x, y), rmse(model.apply(x), y)
    assert before > 0.02
    assert after < before / 3.0, (before, after)


def test_correction_does_not_harm_an_unbiased_setup(scenes):
    rng = np.random.default_rng(5)
    y = np.concatenate([scenes[n][1] for n in ("tour", "fps-demo")])
    x = y + rng.normal(0.0, 0.003, y.shape)  # unbiased, only noise
    model, report = train_correction(x, y, hidden=32, patience=20, epochs=300)
    yt = scenes["slides-demo"][1]
    xt = yt + rng.normal(0.0, 0.003, yt.shape)
    assert rmse(model.apply(xt), yt) < rmse(xt, yt) + 0.001  # stated margin: 1 mm
    assert report.val_rmse_after_m <= report.val_rmse_before_m


def test_identity_fallback_when_nothing_to_learn(scenes):
    y = scenes["fps-demo"][1]
    model, report = train_correction(y, y, hidden=8, epochs=20)
    assert report.identity_fallback
    np.testing.assert_allclose(model.apply(y), y, atol=1e-12)


def test_save_load_round_trip_is_exact(tmp_path, scenes, trained):
    model, _ = trained
    path = model.save(tmp_path / "model.npz")
    back = CorrectionModel.load(path)
    for name in ("w1", "b1", "w2", "b2", "x_mean", "x_std", "y_mean", "y_std"):
        assert np.array_equal(getattr(back, name), getattr(model, name))
    assert back.body == model.body and back.body["height_m"] == 1.75
    x = scenes["slides-demo"][0]
    assert np.array_equal(back.apply(x), model.apply(x))
    back.check_body(TRUE_BODY)
    with pytest.raises(CorrectionModelError, match="another body"):
        back.check_body(Skeleton.from_height(1.60))


def test_load_rejects_other_files(tmp_path):
    bad = tmp_path / "x.npz"
    np.savez(bad, a=np.zeros(3))
    with pytest.raises(CorrectionModelError, match="train-correction"):
        CorrectionModel.load(bad)


def test_too_few_frames_is_a_user_error():
    y = TRUE_BODY.rest_joint_positions_m()[None].repeat(20, axis=0)
    with pytest.raises(AnalysisError, match="paired frames"):
        train_correction(y, y)


def test_stage_corrects_poses_and_measures_cost(scenes, trained):
    model, _ = trained
    stage = CorrectionStage(model, TRUE_BODY)
    x, y = scenes["slides-demo"]
    out = []
    started = time.perf_counter()
    for k in range(len(x)):
        pose = Pose(t_s=k * 0.05, joint_m=x[k], segment_quat=np.tile([1.0, 0, 0, 0], (14, 1)),
                    segment_fresh=np.ones(14, bool), segment_rate_rad_s=np.zeros((14, 3)))
        out.append(stage.process(pose).joint_m)
    per_frame_ms = (time.perf_counter() - started) * 1000 / len(x)
    assert rmse(np.array(out), y) < rmse(x, y) / 3.0
    cost = stage.cost_ms()
    assert cost["count"] == len(x) and 0 < cost["p50_ms"] <= per_frame_ms


def test_heading_frame_is_a_rotation_taking_the_hip_line_to_left(scenes):
    from bodypad.learned.correction import heading_frame

    joints = scenes["tour"][1]
    frame = heading_frame(joints)
    np.testing.assert_allclose(frame @ np.swapaxes(frame, -1, -2), np.broadcast_to(np.eye(3), frame.shape),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(frame), 1.0)
    local, _ = to_local(joints)
    local = local.reshape(len(joints), 14, 3)
    hip_line = local[:, 8] - local[:, 11]  # left_hip - right_hip (joints 9 and 12, pelvis dropped)
    np.testing.assert_allclose(hip_line[:, 0], 0.0, atol=1e-9)
    assert np.all(hip_line[:, 1] > 0)
    rel = joints[:, 1:] - joints[:, :1]
    np.testing.assert_allclose(np.einsum("nji,nkj->nki", frame, rel), local, atol=1e-12)


def test_training_reports_each_finished_epoch_in_order():
    rng = np.random.default_rng(3)
    truth = rng.normal(0.0, 0.3, size=(400, 15, 3))
    seen: list[int] = []
    _, report = train_correction(truth + 0.02, truth, epochs=12, patience=100, on_epoch=seen.append)
    assert seen == list(range(1, report.epochs + 1))
