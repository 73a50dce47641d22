"""The BVH reader, retargeting, and heel strikes of a real CMU walk against the clip's own foot contacts."""

import numpy as np
import pytest

from bodypad.sim import MotionFileError
from bodypad.sim.bvh import parse_bvh
from bodypad.sim.retarget import load_bvh_motion
from tests.support.sim import decode

SMALL = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.01
1 2 3 0 0 0 0 0 0
0 0 0 90 0 0 0 0 0
0 0 0 0 0 0 0 90 0
"""


def test_parse_and_forward_kinematics_by_hand():
    clip = parse_bvh(SMALL, "small.bvh")
    assert [j.name for j in clip.joints] == ["Hips", "Spine"] and clip.n_frames == 3
    assert clip.frame_time_s == 0.01 and clip.duration_s == pytest.approx(0.02)
    positions, rotations = clip.global_poses()
    end = clip.end_site_positions(positions, rotations, 1)
    np.testing.assert_allclose(positions[0], [[1, 2, 3], [1, 12, 3]], atol=1e-12)
    np.testing.assert_allclose(end[0], [1, 17, 3], atol=1e-12)
    # frame 1: the root turned 90 deg about Z carries the spine from +Y to -X
    np.testing.assert_allclose(positions[1, 1], [-10, 0, 0], atol=1e-9)
    np.testing.assert_allclose(end[1], [-15, 0, 0], atol=1e-9)
    # frame 2: the spine's own X rotation (second of its Z X Y channels) tips its end site to +Z
    np.testing.assert_allclose(end[2], [0, 10, 5], atol=1e-9)


@pytest.mark.parametrize("text,needle", [
    (SMALL.replace("MOTION", "MOTON"), "no MOTION section"),
    (SMALL.replace("Zrotation Xrotation Yrotation", "Zrotation Xrotation Wrotation"), "line 9: unknown channel"),
    (SMALL.replace("0 0 0 90 0 0 0 0 0", "0 0 0 90 0 0 0 0"), "every frame needs 9 values (one per channel), frame 2"),
    (SMALL.replace("Frames: 3", "Frames: 5"), "header says 5 frames but 3"),
    (SMALL.replace("OFFSET 0 10 0", "OFFSET 0 ten 0"), "line 8: expected a number, found 'ten'"),
])
def test_malformed_files_name_the_file_and_line(text, needle):
    with pytest.raises(MotionFileError) as info:
        parse_bvh(text, "small.bvh")
    assert needle in str(info.value) and "small.bvh" in str(info.value)


def test_cmu_walk_retargets_onto_the_body(cmu_walk):
    motion = load_bvh_motion(cmu_walk, height_m=1.75)
    assert motion.duration_s == pytest.approx(1246 / 120, abs=0.01)
    t = np.arange(0, motion.duration_s, 0.05)
    pose = motion.pose(t)
    joints = motion.skeleton.forward_kinematics(pose.pelvis_m, pose.segment_quat)
    head, ankles = joints[:, 2, 2], joints[:, [11, 14], 2]
    assert np.all(head > 1.4) and np.all(head < 1.7)           # upright all along
    # planted ankles at the body's ankle height (0.039 H = 6.8 cm); mocap floors are not flat to the cm
    assert ankles.min() > -0.03 and np.median(ankles.min(axis=1)) == pytest.approx(0.068, abs=0.02)
    start, end = pose.pelvis_m[0, :2], pose.pelvis_m[-1, :2]
    assert np.linalg.norm(start) < 1e-3 and end[0] > 1.0 and abs(end[1]) < 0.5 * end[0]  # walks forward (+x)


def test_cmu_walk_heel_strikes_match_the_clips_foot_contacts(cmu_walk):
    """Ground-truth heel strikes through sim://bvh against the raw clip: at each one the foot is low and still
    right after a swing, and every clear swing in the clip ends in one (within 0.5 s)."""
    source, sensors = decode(f"sim://bvh?file={cmu_walk}&speed=max&sensors=1")
    strikes = source.simulation.heel_strikes_s
    assert abs(len(sensors[0]["seq"]) / 200 - source.motion.duration_s) < 0.01  # the stream ends with the clip
    clip = source.motion.clip
    positions, _ = clip.global_poses()
    fs = 1 / clip.frame_time_s
    unit_m = 2.54 / 100 / 0.45  # CMU length unit (dataset README)
    total = 0
    for side, name in (("left", "LeftToe"), ("right", "RightToe")):
        toe = positions[:, clip.index(name)] * unit_m
        height = toe[:, 1]  # BVH: Y up
        speed = np.linalg.norm(np.gradient(toe, axis=0), axis=1) * fs
        floor = np.percentile(height, 5)
        times = strikes[side]
        total += len(times)
        for t in times:
            k = int(round(t * fs))
            after = slice(k, k + int(0.1 * fs))
            assert height[after].min() < floor + 0.05, (side, t)            # down
            assert np.median(speed[after]) < 0.4, (side, t)                 # still
            assert speed[max(0, k - int(0.5 * fs)):k].max() > 0.8, (side, t)  # after a swing
        swing_ends = np.flatnonzero((speed[:-1] > 1.5) & (speed[1:] <= 1.5)) / fs
        for t_swing in swing_ends:
            if t_swing > clip.duration_s - 0.6:
                continue  # a last swing with no landing inside the clip
            assert np.any((times > t_swing - 0.15) & (times < t_swing + 0.5)), (side, t_swing, times)
    assert total >= 12  # about 8 s of walking, both feet
