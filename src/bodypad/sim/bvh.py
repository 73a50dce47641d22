"""A small reader for Biovision Hierarchy (BVH) motion capture files, and their forward kinematics.

Format (Meredith & Maddock, "Motion capture file formats explained", Univ. of Sheffield, 2001):
a ``HIERARCHY`` of joints, each with an ``OFFSET`` from its parent (in the parent's frame, file
length units) and ``CHANNELS`` (positions and/or Euler rotations in degrees, in the listed order),
optional ``End Site`` leaves, then ``MOTION`` with ``Frames:``, ``Frame Time:`` (seconds) and one line
of channel values per frame. A joint's local rotation is the product of its rotation channels in
the order listed (``Zrotation Yrotation Xrotation`` -> R = Rz·Ry·Rx, intrinsic); its global pose is
``G_j = G_parent · Translate(offset + position channels) · R_j``.

Positions and rotations are returned in the file's own axes and units; `retarget.py` maps them
onto bodypad's body. Errors are `MotionFileError` with the file and line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from bodypad.sim.errors import MotionFileError

Array = NDArray[np.float64]

_POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
_ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")


@dataclass(frozen=True)
class BvhJoint:
    """One joint: its parent's index (-1 for the root), offset (file units), channel names, end site."""

    name: str
    parent: int
    offset: tuple[float, float, float]
    channels: tuple[str, ...]
    end_site: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class BvhClip:
    """A parsed clip: joints in file order (parents before children) and the (F, C) channel values."""

    source: str
    joints: tuple[BvhJoint, ...]
    frame_time_s: float
    values: Array

    @property
    def n_frames(self) -> int:
        return int(self.values.shape[0])

    @property
    def duration_s(self) -> float:
        """Time from the first to the last frame, seconds."""
        return (self.n_frames - 1) * self.frame_time_s

    def index(self, name: str) -> int:
        for i, joint in enumerate(self.joints):
            if joint.name == name:
                return i
        raise MotionFileError(f"{self.source}: no joint named {name!r} (joints: "
                              f"{', '.join(j.name for j in self.joints)})")

    def channel_slices(self) -> list[slice]:
        """For each joint, the columns of `values` holding its channels."""
        out, start = [], 0
        for joint in self.joints:
            out.append(slice(start, start + len(joint.channels)))
            start += len(joint.channels)
        return out

    def global_poses(self) -> tuple[Array, list[Rotation]]:
        """Forward kinematics of every frame.

        Returns positions (F, J, 3) in file units and axes, and per joint the (F,) global rotations
        (joint frame to file world frame).
        """
        n = self.n_frames
        positions = np.zeros((n, len(self.joints), 3))
        rotations: list[Rotation] = []
        for j, (joint, cols) in enumerate(zip(self.joints, self.channel_slices(), strict=True)):
            values = self.values[:, cols]
            translation = np.tile(np.asarray(joint.offset, dtype=np.float64), (n, 1))
            axes, angles = "", []
            for k, channel in enumerate(joint.channels):
                if channel in _POSITION_CHANNELS:
                    translation[:, _POSITION_CHANNELS.index(channel)] += values[:, k]
                else:
                    axes += channel[0]
                    angles.append(values[:, k])
            local = (Rotation.from_euler(axes, np.column_stack(angles), degrees=True) if axes
                     else Rotation.identity(n))
            if joint.parent < 0:
                positions[:, j] = translation
                rotations.append(local)
            else:
                parent_rot = rotations[joint.parent]
                positions[:, j] = positions[:, joint.parent] + parent_rot.apply(translation)
                rotations.append(parent_rot * local)
        return positions, rotations

    def end_site_positions(self, positions: Array, rotations: list[Rotation], joint: int) -> Array:
        """(F, 3) position of `joint`'s end site, from `global_poses` output."""
        site = self.joints[joint].end_site
        if site is None:
            raise MotionFileError(f"{self.source}: joint {self.joints[joint].name!r} has no End Site")
        return positions[:, joint] + rotations[joint].apply(np.asarray(site, dtype=np.float64))


class _Tokens:
    """Whitespace tokens of the hierarchy with their line numbers."""

    def __init__(self, lines: list[str], source: str) -> None:
        self.items = [(tok, n + 1) for n, line in enumerate(lines) for tok in line.split()]
        self.pos = 0
        self.source = source

    def error(self, message: str) -> MotionFileError:
        line = self.items[min(self.pos, len(self.items) - 1)][1] if self.items else 1
        return MotionFileError(f"{self.source}, line {line}: {message}; is this a BVH file?")

    def next(self, what: str) -> str:
        """The next token, whatever it is; `what` describes it for the error at the end of the file."""
        if self.pos >= len(self.items):
            raise self.error(f"file ends early (expected {what})")
        self.pos += 1
        return self.items[self.pos - 1][0]

    def expect(self, keyword: str) -> None:
        tok = self.next(repr(keyword))
        if tok != keyword:
            self.pos -= 1
            raise self.error(f"expected {keyword!r}, found {tok!r}")

    def floats(self, count: int) -> tuple[float, ...]:
        out = []
        for _ in range(count):
            tok = self.next("a number")
            try:
                out.append(float(tok))
            except ValueError:
                self.pos -= 1
                raise self.error(f"expected a number, found {tok!r}") from None
        return tuple(out)


def parse_bvh(text: str, source: str = "<bvh>") -> BvhClip:
    """Parse BVH text. `source` names the file in error messages."""
    lines = text.splitlines()
    try:
        motion_line = next(i for i, line in enumerate(lines) if line.strip() == "MOTION")
    except StopIteration:
        raise MotionFileError(f"{source}: no MOTION section; is this a BVH file?") from None
    tokens = _Tokens(lines[:motion_line], source)
    tokens.expect("HIERARCHY")
    joints: list[BvhJoint] = []

    def parse_joint(parent: int) -> None:
        name = tokens.next("a joint name")
        tokens.expect("{")
        tokens.expect("OFFSET")
        ox, oy, oz = tokens.floats(3)
        tokens.expect("CHANNELS")
        count_text = tokens.next("a channel count")
        if not count_text.isdigit():
            raise tokens.error(f"expected a channel count, found {count_text!r}")
        channels = []
        for _ in range(int(count_text)):
            channel = tokens.next("a channel name")
            if channel not in _POSITION_CHANNELS + _ROTATION_CHANNELS:
                tokens.pos -= 1
                raise tokens.error(f"unknown channel {channel!r}")
            channels.append(channel)
        index = len(joints)
        joints.append(BvhJoint(name, parent, (ox, oy, oz), tuple(channels)))
        while True:
            tok = tokens.next("JOINT, End or }")
            if tok == "JOINT":
                parse_joint(index)
            elif tok == "End":
                tokens.expect("Site")
                tokens.expect("{")
                tokens.expect("OFFSET")
                x, y, z = tokens.floats(3)
                tokens.expect("}")
                j = joints[index]
                joints[index] = BvhJoint(j.name, j.parent, j.offset, j.channels, (x, y, z))
            elif tok == "}":
                return
            else:
                tokens.pos -= 1
                raise tokens.error(f"expected JOINT, End Site or '}}', found {tok!r}")

    tokens.expect("ROOT")
    parse_joint(-1)
    if tokens.pos != len(tokens.items):
        raise tokens.error("unexpected text after the root joint")

    header = [line.strip() for line in lines[motion_line + 1: motion_line + 3]]
    if len(header) < 2 or not header[0].startswith("Frames:") or not header[1].startswith("Frame Time:"):
        raise MotionFileError(f"{source}, line {motion_line + 2}: expected 'Frames: N' and 'Frame Time: T' "
                              "after MOTION")
    try:
        n_frames = int(header[0].split(":", 1)[1])
        frame_time = float(header[1].split(":", 1)[1])
    except ValueError:
        raise MotionFileError(f"{source}, line {motion_line + 2}: bad frame count or frame time") from None
    if n_frames < 2 or not frame_time > 0:
        raise MotionFileError(f"{source}: needs at least 2 frames and a positive frame time, found "
                              f"{n_frames} frames of {frame_time} s")
    n_channels = sum(len(j.channels) for j in joints)
    rows = [line for line in lines[motion_line + 3:] if line.strip()]
    if len(rows) < n_frames:
        raise MotionFileError(f"{source}: header says {n_frames} frames but {len(rows)} are present")
    split = [row.split() for row in rows[:n_frames]]
    for i, fields in enumerate(split):
        if len(fields) != n_channels:
            raise MotionFileError(f"{source}: every frame needs {n_channels} values (one per channel), frame {i + 1} "
                                  f"has {len(fields)}")
    try:
        values = np.array(split, dtype=np.float64)
    except ValueError:
        raise MotionFileError(f"{source}: a frame line holds something other than numbers") from None
    return BvhClip(source, tuple(joints), frame_time, values)


def load_bvh(path: str | Path) -> BvhClip:
    """Read and parse a BVH file; `MotionFileError` when it is missing or malformed."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise MotionFileError(f"{path}: cannot read the motion file ({exc.strerror or exc}); check the path") from None
    return parse_bvh(text, str(path))
