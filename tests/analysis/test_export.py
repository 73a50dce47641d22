"""BVH and CSV export: re-imported with an independent BVH reader, the joints come back within 1 mm.

The reader below is written from the format description only (Meredith & Maddock 2001): it parses
the text itself and does forward kinematics with its own elementary rotation matrices, sharing no
code with `bodypad.analysis.export` or `bodypad.sim.bvh`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bodypad.analysis.errors import AnalysisError, ReferenceFormatError
from bodypad.analysis.export import write_bvh
from bodypad.analysis.track import PoseTrack, read_csv, write_csv
from bodypad.core.skeleton import JOINTS, SEGMENTS, Skeleton


def _elementary(axis: str, deg: np.ndarray) -> np.ndarray:
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    if axis == "X":
        rows = [[one, zero, zero], [zero, c, -s], [zero, s, c]]
    elif axis == "Y":
        rows = [[c, zero, s], [zero, one, zero], [-s, zero, c]]
    else:
        rows = [[c, -s, zero], [s, c, zero], [zero, zero, one]]
    return np.moveaxis(np.array(rows), [0, 1], [-2, -1])


def independent_bvh(text: str):
    """Parse BVH text; return {joint name: (F, 3) global position}, {joint name: (F, 3) end site}, frame time."""
    tokens = text.split()
    pos = 0
    joints = []  # (name, parent, offset, channels, end_site)

    def take():
        nonlocal pos
        pos += 1
        return tokens[pos - 1]

    assert take() == "HIERARCHY"
    stack = []
    while True:
        tok = take()
        if tok in ("ROOT", "JOINT"):
            name = take()
            assert take() == "{"
            assert take() == "OFFSET"
            offset = np.array([float(take()) for _ in range(3)])
            assert take() == "CHANNELS"
            channels = [take() for _ in range(int(take()))]
            joints.append([name, stack[-1] if stack else -1, offset, channels, None])
            stack.append(len(joints) - 1)
        elif tok == "End":
            assert take() == "Site" and take() == "{" and take() == "OFFSET"
            joints[stack[-1]][4] = np.array([float(take()) for _ in range(3)])
            assert take() == "}"
        elif tok == "}":
            stack.pop()
        elif tok == "MOTION":
            break
        else:
            raise AssertionError(f"unexpected token {tok}")
    assert take() == "Frames:"
    n = int(take())
    assert take() == "Frame" and take() == "Time:"
    frame_time = float(take())
    values = np.array([float(v) for v in tokens[pos:]]).reshape(n, -1)
    col = 0
    positions, rotations, ends = {}, {}, {}
    for name, parent, offset, channels, end in joints:
        trans = np.tile(offset, (n, 1))
        rot = np.tile(np.eye(3), (n, 1, 1))
        for ch in channels:
            if ch.endswith("position"):
                trans[:, "XYZ".index(ch[0])] += values[:, col]
            else:
                rot = rot @ _elementary(ch[0], values[:, col])
            col += 1
        if parent < 0:
            positions[name], rotations[name] = trans, rot
        else:
            pname = joints[parent][0]
            positions[name] = positions[pname] + np.einsum("fij,fj->fi", rotations[pname], trans)
            rotations[name] = rotations[pname] @ rot
        if end is not None:
            ends[name] = positions[name] + np.einsum("fij,j->fi", rotations[name], end)
    assert col == values.shape[1]
    return positions, ends, frame_time


def joints_from_bvh(text: str, unit_m: float) -> np.ndarray:
    """bodypad joints (F, 15, 3) in the world frame from the independent reader's positions."""
    positions, ends, _ = independent_bvh(text)
    world_from_bvh = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # x=z_b, y=x_b, z=y_b
    n = next(iter(positions.values())).shape[0]
    out = np.full((n, len(JOINTS), 3), np.nan)
    out[:, 0] = positions["pelvis"]
    for s in SEGMENTS:
        out[:, JOINTS.index(s.parent)] = positions[s.name]
        if s.name in ends:
            out[:, JOINTS.index(s.child)] = ends[s.name]
    return out @ world_from_bvh.T * unit_m


@pytest.mark.parametrize("units, unit_m", [("cm", 0.01), ("m", 1.0)])
def test_bvh_reimports_to_the_same_joints_sim(tmp_path, fps_track, fps_sim, units, unit_m):
    path = write_bvh(fps_track, tmp_path / "fps.bvh", fps_sim.motion.skeleton, units=units)
    text = path.read_text()
    _, _, frame_time = independent_bvh(text)
    assert frame_time == pytest.approx(0.01, abs=1e-9)
    joints = joints_from_bvh(text, unit_m)
    assert not np.isnan(joints).any()
    err = np.linalg.norm(joints - fps_track.joint_m, axis=-1)
    assert err.max() < 1e-3, err.max()


def test_bvh_reimports_wild_orientations(tmp_path, random_track):
    path = write_bvh(random_track, tmp_path / "wild.bvh", Skeleton.from_height(1.8))
    joints = joints_from_bvh(path.read_text(), 0.01)
    err = np.linalg.norm(joints - random_track.joint_m, axis=-1)
    assert err.max() < 1e-3, err.max()


def test_bvh_euler_channels_are_continuous(tmp_path, random_track):
    text = write_bvh(random_track, tmp_path / "wild.bvh", Skeleton.from_height(1.8)).read_text()
    motion = text.split("Frame Time:")[1].splitlines()[1:]
    values = np.array([[float(v) for v in line.split()] for line in motion if line.strip()])
    jumps = np.abs(np.diff(values[:, 3:], axis=0))
    assert np.percentile(jumps, 99) < 90.0  # no 360° wraps between neighbouring frames


def test_bvh_resamples_irregular_frames(tmp_path, fps_sim):
    t = np.sort(np.random.default_rng(1).uniform(0.0, 2.0, 150))
    track = PoseTrack.from_truth(fps_sim.truth(t))
    text = write_bvh(track, tmp_path / "irregular.bvh", fps_sim.motion.skeleton).read_text()
    _, _, frame_time = independent_bvh(text)
    joints = joints_from_bvh(text, 0.01)
    grid = track.t_s[0] + np.arange(joints.shape[0]) * frame_time
    expected = PoseTrack.from_truth(fps_sim.truth(grid)).joint_m
    assert np.abs(joints - expected).max() < 0.02  # slerp between ~13 ms frames of a smooth motion


def test_bvh_rejects_unknown_units(tmp_path, fps_track):
    with pytest.raises(AnalysisError, match="units"):
        write_bvh(fps_track, tmp_path / "x.bvh", units="furlong")


def test_csv_round_trip(tmp_path, fps_track):
    path = write_csv(fps_track, tmp_path / "poses.csv")
    lines = path.read_text().splitlines()
    assert "metres" in lines[0] and lines[1].startswith("t_s,pelvis_x_m,pelvis_y_m,pelvis_z_m,")
    back = read_csv(path)
    assert len(back) == len(fps_track)
    np.testing.assert_allclose(back.t_s, fps_track.t_s, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(back.joint_m, fps_track.joint_m, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(back.segment_quat, fps_track.segment_quat, rtol=1e-9, atol=1e-12)


def test_csv_reader_rejects_foreign_files(tmp_path):
    bad = tmp_path / "other.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(ReferenceFormatError, match="pose CSV"):
        read_csv(bad)


def test_elementary_rotations_are_right_handed():
    r = _elementary("Z", np.array(90.0))
    np.testing.assert_allclose(r @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    assert math.isclose(np.linalg.det(_elementary("X", np.array(33.0))), 1.0)


def test_fitted_skeleton_matches_the_track(fps_track, fps_sim):
    from bodypad.analysis.export import fitted_skeleton, fk_mismatch_m

    fitted = fitted_skeleton(fps_track)
    assert fk_mismatch_m(fps_track, fitted) < 1e-6
    np.testing.assert_allclose(fitted.rest_vectors_m, fps_sim.motion.skeleton.rest_vectors_m, atol=1e-9)
    assert fk_mismatch_m(fps_track, Skeleton.from_height(1.6)) > 0.05
