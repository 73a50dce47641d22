"""A motion capture clip (BVH) retargeted onto bodypad's 15-joint body, as a `Motion`.

Retargeting keeps the clip's segment *directions* and *twists* and bodypad's segment *lengths*:

1. Forward kinematics of the clip (`bvh.py`) gives every joint's position and global rotation.
2. The clip's axes are mapped to bodypad's (x forward, y left, z up): up is the file's +Y (the BVH
   convention), left points from the right hip to the left hip in the clip's rest offsets, and
   forward = left x up. The whole clip is then turned about z so the subject faces +x at its first
   frame, and moved so the pelvis starts over the origin.
3. For each bodypad segment the direction from its parent point to its child point is taken from
   the clip (the pelvis point is midway between the hips; the head point halfway up the head), and
   the orientation is the clip bone's global rotation followed by the smallest rotation that turns
   the bodypad rest vector onto that direction (so the twist about the segment follows the clip).
4. The pelvis travels as in the clip, scaled by the ratio of leg lengths (bodypad / clip), and is
   raised or lowered once so the ankles stand at bodypad's ankle height when a foot is flat down.
5. Positions and orientations are low-pass filtered (4th-order zero-phase Butterworth, 8 Hz by
   default: motion capture marker noise would otherwise dominate the second derivatives, cf.
   Winter 2009 §3.4, 6 Hz for gait) and interpolated with C2 cubic splines, so the synthetic
   accelerometers see a smooth trajectory.

Heel strikes (initial contacts) are found on the clip's feet: a foot is down when its lowest point
(toe joint, else ankle) is within 4 cm of that foot's floor level and moving slower than 0.3 m/s,
and stays down for most of the next 0.1 s; a heel strike is the first down frame within 0.5 s after
a swing (the toe faster than 1 m/s).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline
from scipy.signal import butter, filtfilt
from scipy.spatial.transform import Rotation

from bodypad.core.skeleton import JOINT_INDEX, SEGMENTS, Skeleton
from bodypad.sim.bvh import BvhClip, load_bvh
from bodypad.sim.errors import MotionFileError
from bodypad.sim.motion import Event, Pose, xyzw_to_wxyz
from bodypad.sim.posing import SIDES

Array = NDArray[np.float64]

#: Candidate joint names per role, first match wins (CMU / cgspeed "3dsMax-friendly" and
#: MotionBuilder-style names). ``{S}`` is Left or Right, ``{s}`` L or R.
JOINT_NAMES: dict[str, tuple[str, ...]] = {
    "hip": ("{S}Hip", "{S}UpLeg", "{s}Hip", "{S}Thigh"),
    "knee": ("{S}Knee", "{S}Leg", "{s}Knee", "{S}Shin"),
    "ankle": ("{S}Ankle", "{S}Foot", "{s}Ankle"),
    "toe": ("{S}Toe", "{S}ToeBase", "{s}Toe"),
    "collar": ("{S}Collar",),
    "shoulder": ("{S}Arm", "{S}Shoulder", "{s}Shoulder", "{S}UpperArm"),
    "elbow": ("{S}Elbow", "{S}ForeArm", "{s}Elbow"),
    "wrist": ("{S}Wrist", "{S}Hand", "{s}Wrist"),
}
CENTRE_NAMES: dict[str, tuple[str, ...]] = {"chest": ("Chest2", "Spine2", "Spine1", "Chest", "Spine"),
                                            "head": ("Head",)}
OPTIONAL_ROLES = ("toe", "collar")

DEFAULT_LOWPASS_HZ = 8.0
CONTACT_HEIGHT_M = 0.04
CONTACT_SPEED_M_S = 0.3
SWING_SPEED_M_S = 1.0
#: How far the clip's splines extrapolate beyond its ends before the pose is held, seconds.
EDGE_MARGIN_S = 0.02
#: A contact must begin within this long after the swing, seconds.
MAX_SWING_TO_CONTACT_S = 0.5
#: ... and last: the foot down for at least 75 % of this long, seconds.
MIN_CONTACT_S = 0.1


def _roles(clip: BvhClip) -> dict[str, int]:
    """Joint index per role (``chest``, ``head``, ``left_hip``, ``right_wrist`` …) from the joint names."""
    names = {j.name: i for i, j in enumerate(clip.joints)}
    wanted = dict(CENTRE_NAMES)
    for side, big, small in (("left", "Left", "L"), ("right", "Right", "R")):
        for role, candidates in JOINT_NAMES.items():
            wanted[f"{side}_{role}"] = tuple(c.format(S=big, s=small) for c in candidates)
    roles: dict[str, int] = {}
    for role, candidates in wanted.items():
        found = next((names[c] for c in candidates if c in names), None)
        if found is not None:
            roles[role] = found
        elif role.split("_", 1)[-1] not in OPTIONAL_ROLES:
            raise MotionFileError(f"{clip.source}: no joint for the {role.replace('_', ' ')} (looked for "
                                  f"{', '.join(candidates)}); bodypad reads CMU-style BVH skeletons")
    return roles


def _min_rotation(a: Array, b: Array) -> Rotation:
    """(N,) smallest rotations taking unit vectors a (N, 3) onto b (N, 3)."""
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=1)
    c = np.sum(a * b, axis=1)
    angle = np.arctan2(s, c)
    safe = np.where(s[:, None] > 1e-12, axis / np.maximum(s, 1e-12)[:, None], 0.0)
    return Rotation.from_rotvec(safe * angle[:, None])


def _lowpass(x: Array, fs: float, cutoff_hz: float) -> Array:
    if cutoff_hz <= 0 or cutoff_hz >= fs / 2 or len(x) < 16:
        return x
    b, a = butter(2, cutoff_hz / (fs / 2))
    return filtfilt(b, a, x, axis=0, padlen=min(len(x) - 1, 3 * max(len(a), len(b))))


def detect_heel_strikes(foot_m: Array, fs: float) -> Array:
    """Frame indices of initial contacts for one foot's lowest point trajectory (F, 3), metres, z up."""
    speed = np.linalg.norm(np.gradient(foot_m, axis=0) * fs, axis=1)
    floor = np.percentile(foot_m[:, 2], 5)
    down = (foot_m[:, 2] < floor + CONTACT_HEIGHT_M) & (speed < CONTACT_SPEED_M_S)
    swing = speed > SWING_SPEED_M_S
    strikes: list[int] = []
    i, n = 0, len(speed)
    limit = int(round(MAX_SWING_TO_CONTACT_S * fs))
    hold = max(1, int(round(MIN_CONTACT_S * fs)))
    lasting = np.convolve(down.astype(float), np.ones(hold) / hold, mode="full")[hold - 1:] >= 0.75
    down = down & lasting
    while i < n:
        if not swing[i]:
            i += 1
            continue
        end = i
        while end < n and swing[end]:
            end += 1
        j = end
        while j < n and j - end <= limit and not down[j]:
            if swing[j]:  # the swing resumed before any contact: one swing
                while j < n and swing[j]:
                    j += 1
                end = j
                continue
            j += 1
        if j < n and down[j] and j - end <= limit and (not strikes or j > strikes[-1]):
            strikes.append(j)
        i = max(j, end + 1)
    return np.array(strikes, dtype=np.int64)


class BvhMotion:
    """A BVH clip as a `Motion` on `skeleton`; times from 0 to `duration_s`, held after."""

    def __init__(self, clip: BvhClip, skeleton: Skeleton, lowpass_hz: float = DEFAULT_LOWPASS_HZ) -> None:
        self.clip = clip
        self.skeleton = skeleton
        self.name = Path(clip.source).stem
        fs = 1.0 / clip.frame_time_s
        self.duration_s = clip.duration_s
        roles = _roles(clip)
        positions, rotations = clip.global_poses()
        n = clip.n_frames

        # Clip axes -> body axes (rows: body x, y, z in clip coordinates).
        offsets = {i: np.asarray(j.offset) for i, j in enumerate(clip.joints)}
        rest = self._rest_positions(clip, offsets)
        up = np.array([0.0, 1.0, 0.0])
        left = rest[roles["left_hip"]] - rest[roles["right_hip"]]
        left = left - up * (left @ up)
        left /= np.linalg.norm(left)
        axes = np.stack([np.cross(left, up), left, up])
        to_body = Rotation.from_matrix(axes)

        def body(p: Array) -> Array:
            return p @ axes.T

        points = {role: body(positions[:, index]) for role, index in roles.items()}
        points["pelvis"] = 0.5 * (points["left_hip"] + points["right_hip"])
        head = roles["head"]
        if clip.joints[head].end_site is not None:
            points["head"] = 0.5 * (points["head"] + body(clip.end_site_positions(positions, rotations, head)))

        # Face +x at the first frame, start over the origin.
        lateral = points["left_hip"][0] - points["right_hip"][0]
        heading = np.arctan2(lateral[1], lateral[0]) - np.pi / 2
        turn = Rotation.from_rotvec([0.0, 0.0, -heading])
        start = points["pelvis"][0].copy()
        start[2] = 0.0
        points = {k: turn.apply(v - start) for k, v in points.items()}
        frame = turn * to_body

        def bone(role: str) -> Rotation:
            return frame * rotations[roles[role]] * to_body.inv()

        refs = {"chest": bone("chest"), "head": bone("head")}
        for side in SIDES:
            refs[f"{side}_clavicle"] = bone(f"{side}_collar") if f"{side}_collar" in roles else refs["chest"]
            refs[f"{side}_upper_arm"] = bone(f"{side}_shoulder")
            refs[f"{side}_forearm"] = bone(f"{side}_elbow")
            refs[f"{side}_pelvis"] = frame * rotations[0] * to_body.inv()
            refs[f"{side}_thigh"] = bone(f"{side}_hip")
            refs[f"{side}_shin"] = bone(f"{side}_knee")
        point_of = {"pelvis": "pelvis", "chest": "chest", "head": "head"}
        for side in SIDES:
            for joint in ("shoulder", "elbow", "wrist", "hip", "knee", "ankle"):
                point_of[f"{side}_{joint}"] = f"{side}_{joint}"

        quat = np.empty((n, len(SEGMENTS), 4))
        rest_dirs = skeleton.rest_vectors_m / np.linalg.norm(skeleton.rest_vectors_m, axis=1, keepdims=True)
        for s, segment in enumerate(SEGMENTS):
            direction = points[point_of[segment.child]] - points[point_of[segment.parent]]
            direction /= np.linalg.norm(direction, axis=1, keepdims=True)
            ref = refs[segment.name]
            rot = _min_rotation(ref.apply(rest_dirs[s]), direction) * ref
            q = xyzw_to_wxyz(rot.as_quat())
            # Continuous sign over time so filtering and interpolation do not cross the double cover.
            flips = np.cumsum(np.r_[0, (np.sum(q[1:] * q[:-1], axis=1) < 0)]) % 2 == 1
            q[flips] *= -1
            quat[:, s] = q

        # Pelvis path scaled to bodypad's legs, then raised so planted ankles stand at ankle height.
        clip_leg = float(np.mean([np.linalg.norm(rest[roles[f"{s}_knee"]] - rest[roles[f"{s}_hip"]])
                                  + np.linalg.norm(rest[roles[f"{s}_ankle"]] - rest[roles[f"{s}_knee"]])
                                  for s in SIDES]))
        scale = (skeleton.lengths_m["thigh_m"] + skeleton.lengths_m["shin_m"]) / clip_leg
        self.scale = scale
        pelvis = points["pelvis"] * scale
        quat = _lowpass(quat, fs, lowpass_hz)
        quat /= np.linalg.norm(quat, axis=2, keepdims=True)
        pelvis = _lowpass(pelvis, fs, lowpass_hz)
        frames_t = np.arange(n) * clip.frame_time_s
        joints = skeleton.forward_kinematics(pelvis, quat)

        strikes: dict[str, Array] = {}
        for side in SIDES:
            foot = points[f"{side}_toe"] if f"{side}_toe" in points else points[f"{side}_ankle"]
            strikes[side] = frames_t[detect_heel_strikes(_lowpass(foot * scale, fs, lowpass_hz), fs)]
        self.heel_strikes_s = strikes
        # Floor: the lower bodypad ankle is at ankle height when a foot is flat on the floor, taken as the
        # 10th percentile over the clip (landings on the toes raise the ankle, swings more).
        lower = np.minimum(joints[:, JOINT_INDEX["left_ankle"], 2], joints[:, JOINT_INDEX["right_ankle"], 2])
        planted = float(np.percentile(lower, 10))
        pelvis[:, 2] += skeleton.lengths_m["ankle_height_m"] - planted
        self._pelvis = CubicSpline(frames_t, pelvis)
        self._quat = CubicSpline(frames_t, quat.reshape(n, -1))
        self.events = sorted((Event("heel_strike", float(t), float(t), float(t), side)
                              for side in SIDES for t in strikes[side]), key=lambda e: e.t_start_s)

    @staticmethod
    def _rest_positions(clip: BvhClip, offsets: dict[int, Array]) -> Array:
        rest = np.zeros((len(clip.joints), 3))
        for i, joint in enumerate(clip.joints):
            rest[i] = offsets[i] + (rest[joint.parent] if joint.parent >= 0 else 0.0)
        return rest

    def pose(self, t_s: Array) -> Pose:
        # The splines continue a little past both ends (so derivatives at 0 and at the end are one-sided
        # free), then the pose is held.
        margin = EDGE_MARGIN_S
        t = np.clip(np.asarray(t_s, dtype=np.float64), -margin, self.duration_s + margin)
        q = self._quat(t).reshape(len(t), len(SEGMENTS), 4)
        q /= np.linalg.norm(q, axis=2, keepdims=True)
        return Pose(pelvis_m=self._pelvis(t), segment_quat=q)


def load_bvh_motion(path: str | Path, height_m: float = 1.75, lowpass_hz: float = DEFAULT_LOWPASS_HZ,
                    **body: float) -> BvhMotion:
    """Read a BVH file and retarget it onto a body of `height_m` (other `BodyDimensions` in `body`)."""
    return BvhMotion(load_bvh(path), Skeleton.from_height(height_m, **body), lowpass_hz)

