"""`compare`: a reference shifted in time, moved rigidly (and scaled) with known errors added."""

from __future__ import annotations

import numpy as np
import pytest

from bodypad.analysis.compare import Reference, compare, load_reference, umeyama
from bodypad.analysis.errors import AnalysisError, ReferenceFormatError
from bodypad.analysis.export import write_bvh
from bodypad.analysis.track import PoseTrack, write_csv
from bodypad.core import quat
from bodypad.core.skeleton import JOINTS

LAG_S = 0.373
ROT = quat.to_matrix(quat.from_axis_angle([0.2, -0.4, 1.0], 2.1))
SHIFT_M = np.array([1.5, -0.7, 0.25])


def shifted_reference(sim, scale: float = 1.0, noise_m: dict[str, float] | None = None, rate_hz: float = 100.0,
                      seed: int = 3) -> Reference:
    """Reference samples at its own clock tau, showing the body at bodypad time tau + LAG_S,
    in axes p_ref = R^T (p - t) / scale, with white noise (std per axis, bodypad metres) on some joints."""
    tau = np.arange(0.0, 7.0, 1.0 / rate_hz) + 0.0021
    joints = sim.truth(tau + LAG_S).joint_m.copy()
    rng = np.random.default_rng(seed)
    for name, sigma in (noise_m or {}).items():
        joints[:, JOINTS.index(name)] += rng.normal(0.0, sigma, (len(tau), 3))
    return Reference(tau, ((joints - SHIFT_M) @ ROT) / scale, "synthetic")


def test_umeyama_recovers_a_similarity():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(50, 3))
    dst = 2.5 * src @ ROT.T + SHIFT_M
    s, r, t = umeyama(src, dst, scale=True)
    assert s == pytest.approx(2.5)
    np.testing.assert_allclose(r, ROT, atol=1e-12)
    np.testing.assert_allclose(t, SHIFT_M, atol=1e-12)


def test_compare_recovers_offset_and_transform_and_known_error(fps_sim, fps_track):
    sigma = 0.005
    result = compare(fps_track, shifted_reference(fps_sim, noise_m={"left_wrist": sigma}))
    assert result.lag_s == pytest.approx(LAG_S, abs=1e-3)
    np.testing.assert_allclose(result.rotation, ROT, atol=1e-3)
    np.testing.assert_allclose(result.translation_m, SHIFT_M, atol=2e-3)
    assert result.scale == 1.0
    # white noise of sigma per axis: RMSE of the 3-D distance is sigma * sqrt(3)
    assert result.rmse_m["left_wrist"] == pytest.approx(sigma * np.sqrt(3), rel=0.08)
    clean = [result.rmse_m[j] for j in JOINTS if j != "left_wrist"]
    assert max(clean) < 1e-3
    # the noisy joint is jittery in the reference, bodypad's (the truth) is smooth
    assert result.reference_jitter_m["left_wrist"] > 5 * result.jitter_m["left_wrist"]
    assert result.as_dict()["joints"]["left_wrist"]["rmse_m"] > 0
    assert "left_wrist" in result.table()


def test_compare_recovers_scale_of_a_reference_in_other_units(fps_sim, fps_track):
    result = compare(fps_track, shifted_reference(fps_sim, scale=0.01), scale=True)  # "centimetres"
    assert result.scale == pytest.approx(0.01, rel=1e-4)
    assert result.lag_s == pytest.approx(LAG_S, abs=1e-3)
    assert result.overall_rmse_m < 1e-3


def test_compare_with_a_kinect_rate_csv_reference(tmp_path, fps_sim, fps_track):
    ref = shifted_reference(fps_sim, rate_hz=30.0)
    path = tmp_path / "kinect.csv"
    cols = ["t_s"] + [f"{j}_{a}_mm" for j in JOINTS[:9] for a in "xyz"]
    rows = np.column_stack([ref.t_s, ref.joint_m[:, :9].reshape(len(ref.t_s), -1) * 1000])
    rows[10, 5] = np.nan  # an occluded sample
    with path.open("w") as f:
        f.write("# synthetic camera joints\n" + ",".join(cols) + "\n")
        for row in rows:
            f.write(",".join("" if np.isnan(v) else f"{v:.4f}" for v in row) + "\n")
    loaded = load_reference(path)
    assert loaded.joints_present == JOINTS[:9]
    result = compare(fps_track, loaded)
    assert set(result.rmse_m) == set(JOINTS[:9])
    assert result.lag_s == pytest.approx(LAG_S, abs=3e-3)
    assert result.overall_rmse_m < 5e-3  # linear interpolation of a 30 Hz reference


def test_compare_against_own_bvh_and_csv_exports_is_exact(tmp_path, fps_sim, fps_track):
    bvh = write_bvh(fps_track, tmp_path / "ref.bvh", fps_sim.motion.skeleton)
    csv = write_csv(fps_track, tmp_path / "ref.csv")
    for path in (bvh, csv):
        result = compare(fps_track, load_reference(path), max_lag_s=0.5)
        assert abs(result.lag_s) < 1e-3
        assert result.overall_rmse_m < 1e-3
        np.testing.assert_allclose(result.rotation, np.eye(3), atol=1e-4)


def test_compare_real_cmu_bvh_against_itself(tmp_path):
    import os
    from pathlib import Path

    clip = Path(os.environ.get("BODYPAD_DATA", "../shared/datasets")) / "cmu_bvh" / "131_01.bvh"
    if not clip.is_file():
        pytest.skip(f"{clip} not present (set BODYPAD_DATA)")
    ref = load_reference(clip, bvh_unit_m=0.056444)
    assert len(ref.joints_present) == len(JOINTS)
    track = PoseTrack(ref.t_s, ref.joint_m, np.tile([1.0, 0, 0, 0], (len(ref.t_s), 14, 1)))
    result = compare(track, Reference(ref.t_s - 0.25, ref.joint_m @ ROT, "moved"), max_lag_s=1.0)
    assert result.lag_s == pytest.approx(0.25, abs=2e-3)
    assert result.overall_rmse_m < 2e-3


def test_compare_errors_are_one_line(fps_track, tmp_path):
    ref = Reference.from_track(fps_track)
    with pytest.raises(AnalysisError, match="unknown joint"):
        compare(fps_track, ref, joints=["nose", "chest"])
    far = Reference(ref.t_s + 100.0, ref.joint_m)
    with pytest.raises(AnalysisError, match="overlap"):
        compare(fps_track, far)
    bad = tmp_path / "bad.csv"
    bad.write_text("time,a\n1,2\n3,4\n")
    with pytest.raises(ReferenceFormatError, match="t_s"):
        load_reference(bad)
