"""A pose track: the skeleton's output over time as plain arrays, and where tracks come from.

Every analysis function (export, plots, compare, correction) takes a `PoseTrack`, built from a
sequence of `bodypad.core.pose.Pose` values (`PoseTrack.from_poses`), from the simulator's ground
truth (`PoseTrack.from_truth`), from a pose CSV written by `bodypad.analysis.export.write_csv`, or by
running the real pipeline over a recorded session (`poses_from_session`).

Frames and units follow DESIGN.md: world z-up, metres, seconds, quaternions scalar-first
(w, x, y, z) segment to world, joints and segments in `bodypad.core.skeleton` order.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

from bodypad.analysis.errors import AnalysisError, ReferenceFormatError
from bodypad.core import quat
from bodypad.core.skeleton import JOINTS, SEGMENT_NAMES, SEGMENTS

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PoseTrack:
    """N poses: `t_s` (N,) seconds, increasing; `joint_m` (N, 15, 3) metres, world z-up, `JOINTS`
    order; `segment_quat` (N, 14, 4) scalar-first segment->world, `SEGMENTS` order."""

    t_s: Array
    joint_m: Array
    segment_quat: Array

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=np.float64)
        j = np.asarray(self.joint_m, dtype=np.float64)
        q = np.asarray(self.segment_quat, dtype=np.float64)
        n = t.shape[0] if t.ndim == 1 else -1
        if t.ndim != 1 or j.shape != (n, len(JOINTS), 3) or q.shape != (n, len(SEGMENTS), 4):
            raise ValueError(f"PoseTrack needs t_s (N,), joint_m (N, {len(JOINTS)}, 3), segment_quat "
                             f"(N, {len(SEGMENTS)}, 4); got {t.shape}, {j.shape}, {q.shape}")
        if n > 1 and not np.all(np.diff(t) > 0):
            raise ValueError("PoseTrack times must be strictly increasing")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "joint_m", j)
        object.__setattr__(self, "segment_quat", q)

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    @property
    def pelvis_m(self) -> Array:
        """(N, 3) root (pelvis) position, metres."""
        return self.joint_m[:, 0, :]

    @property
    def rate_hz(self) -> float:
        """Median frame rate, Hz (0 for fewer than two frames)."""
        if len(self) < 2:
            return 0.0
        return float(1.0 / np.median(np.diff(self.t_s)))

    @classmethod
    def from_poses(cls, poses: Iterable[Any]) -> PoseTrack:
        """From `Pose` values (anything with `t_s`, `joint_m` (15, 3), `segment_quat` (14, 4)).

        Poses with a time not after the previous one are dropped (a replay lap restarting, say).
        """
        ts: list[float] = []
        joints: list[Array] = []
        quats: list[Array] = []
        for pose in poses:
            if ts and pose.t_s <= ts[-1]:
                continue
            ts.append(float(pose.t_s))
            joints.append(np.asarray(pose.joint_m, dtype=np.float64))
            quats.append(np.asarray(pose.segment_quat, dtype=np.float64))
        if not ts:
            raise AnalysisError("no poses to analyse: the session produced no skeleton output "
                                "(record with every sensor on and calibrated, then try again)")
        return cls(np.array(ts), np.stack(joints), np.stack(quats))

    @classmethod
    def from_truth(cls, truth: Any) -> PoseTrack:
        """From simulator ground truth (`bodypad.sim.simulation.Truth`: t_s, joint_m, segment_quat)."""
        return cls(np.asarray(truth.t_s), np.asarray(truth.joint_m), np.asarray(truth.segment_quat))

    def window(self, start_s: float | None = None, end_s: float | None = None) -> PoseTrack:
        """The frames with ``start_s <= t_s < end_s`` (either bound optional)."""
        keep = np.ones(len(self), dtype=bool)
        if start_s is not None:
            keep &= self.t_s >= start_s
        if end_s is not None:
            keep &= self.t_s < end_s
        return PoseTrack(self.t_s[keep], self.joint_m[keep], self.segment_quat[keep])

    def resample(self, t_s: Array) -> PoseTrack:
        """The track at times `t_s` (M,), inside its time range: joints linearly, segments by slerp."""
        t = np.asarray(t_s, dtype=np.float64)
        if len(self) < 2:
            raise AnalysisError("a track needs at least two frames to be resampled (record longer)")
        if t.size and (t[0] < self.t_s[0] - 1e-9 or t[-1] > self.t_s[-1] + 1e-9):
            raise ValueError("resample times must lie inside the track's time range")
        t = np.clip(t, self.t_s[0], self.t_s[-1])
        flat = self.joint_m.reshape(len(self), -1)
        joints = np.stack([np.interp(t, self.t_s, flat[:, k]) for k in range(flat.shape[1])], axis=1)
        quats = np.empty((t.size, len(SEGMENTS), 4))
        for s in range(len(SEGMENTS)):
            slerp = Slerp(self.t_s, Rotation.from_quat(quat.to_scipy(quat.normalize(self.segment_quat[:, s]))))
            quats[:, s] = quat.canonical(quat.from_scipy(slerp(t).as_quat()))
        return PoseTrack(t, joints.reshape(t.size, len(JOINTS), 3), quats)

    def uniform(self, rate_hz: float | None = None) -> PoseTrack:
        """Resampled on a uniform grid from the first frame at `rate_hz` (default: the median rate).

        Returns the track itself when its frames are already uniform at that rate (within 1 µs).
        """
        rate = float(rate_hz) if rate_hz else self.rate_hz
        if rate <= 0:
            raise AnalysisError("a track needs at least two frames for a frame rate (record longer)")
        n = int(np.floor((self.t_s[-1] - self.t_s[0]) * rate + 1e-9)) + 1
        grid = self.t_s[0] + np.arange(n) / rate
        if n == len(self) and np.allclose(grid, self.t_s, rtol=0, atol=1e-6):
            return self
        return self.resample(grid)


def poses_from_session(path: str | Path, *, filter_name: str | None = None, body: Any = None,
                       calibration: Any = None, start_s: float | None = None, end_s: float | None = None,
                       calibrate: bool = False, calibrated_only: bool = False,
                       on_progress: Callable[[float], None] | None = None) -> list[Any]:
    """Run the real pipeline (FusionStage + SkeletonStage) over a recorded session; return its Poses.

    `path` is a session file (``.bpr``) or a raw CSV import (as ``replay://`` reads it);
    `filter_name` picks the fusion filter (default: the fusion stage's default); `body` and
    `calibration` are a body configuration and a calibration (paths or loaded, as
    `bodypad.stages.pose_stages` takes them); `start_s`/`end_s` restrict
    the replay window (seconds from the first chunk); `calibrate` starts the skeleton stage's
    calibration procedure at the first tick (a session that begins with the calibration routine);
    `calibrated_only` keeps only poses made after calibration. Replays at full speed.
    `on_progress(fraction)` (0..1) is called as the poses come, for a .bpr session (its span is read
    first, from the record headers); not for a CSV import.
    """
    from bodypad.pipeline import Pipeline
    from bodypad.stages import pose_stages
    from bodypad.transports import open_source

    p = Path(path).expanduser().resolve()
    if not p.is_file():
        raise AnalysisError(f"{path}: no such session file (give the path of a .bpr recording or a pose .csv)")
    url = "replay://" + quote(str(p)) + "?speed=max&tick_ms=0"  # a pose for every recorded chunk
    if start_s is not None:
        url += f"&start_s={start_s}"
    if end_s is not None:
        url += f"&end_s={end_s}"
    poses: list[Any] = []
    span = _session_span_s(p, start_s, end_s) if on_progress is not None else None

    class _Collect:
        name = "collect"

        def process(self, value: Any) -> None:
            if value is not None and hasattr(value, "joint_m"):
                poses.append(value)
                if span is not None and on_progress is not None:
                    on_progress((value.t_s - span[0]) / span[1])

        def close(self) -> None:
            """Nothing held."""

    stages = pose_stages(filter_name, body, calibration, calibrate=calibrate)
    Pipeline(open_source(url), [*stages, _Collect()]).run()
    if calibrated_only:
        poses = [p for p in poses if getattr(p, "calibrated", True)]
    return poses


def _session_span_s(path: Path, start_s: float | None, end_s: float | None) -> tuple[float, float] | None:
    """(first chunk time played, seconds played) of a .bpr session's replay window; None for other files
    or an empty window."""
    from bodypad.files.session import RecordingError, read_session

    try:
        times = [chunk.t_s for chunk in read_session(path).chunks()]
    except RecordingError:
        return None
    if not times:
        return None
    first = times[0] + (start_s or 0.0)
    last = min(times[-1], times[0] + end_s) if end_s is not None else times[-1]
    return (first, last - first) if last > first else None


def load_track(path: str | Path, **session_options: Any) -> PoseTrack:
    """A track from a pose CSV (written by `export.write_csv`) or a session / raw CSV import (posed by the pipeline)."""

    p = Path(path)
    if is_pose_csv(p):
        return read_csv(p)
    return PoseTrack.from_poses(poses_from_session(p, **session_options))


def stack_joints(names: Sequence[str]) -> list[int]:
    """Indices into `JOINTS` of `names`; an unknown name is an error that lists the valid ones."""
    out = []
    for name in names:
        if name not in JOINTS:
            raise AnalysisError(f"unknown joint {name!r}; joints are: {', '.join(JOINTS)}")
        out.append(JOINTS.index(name))
    return out


# -- the pose CSV (the format `bodypad export --csv` writes; see `bodypad.analysis.export`) --------------
CSV_MAGIC = "# bodypad poses"
CSV_HEADER_COMMENT = (CSV_MAGIC + ": world frame z-up (x forward, y left); t_s seconds; joint positions metres; "
                      "segment quaternions scalar-first (w, x, y, z), segment to world")


def csv_columns() -> list[str]:
    """The pose CSV's column names (see the module docstring)."""
    cols = ["t_s"]
    cols += [f"{j}_{a}_m" for j in JOINTS for a in "xyz"]
    cols += [f"{s}_q{c}" for s in SEGMENT_NAMES for c in "wxyz"]
    return cols


def write_csv(track: PoseTrack, path: str | Path) -> Path:
    """Write `track` as a pose CSV at `path`: t_s, joint positions (m), segment quaternions."""
    p = Path(path)
    n = len(track)
    data = np.concatenate([track.t_s[:, None], track.joint_m.reshape(n, -1), track.segment_quat.reshape(n, -1)],
                          axis=1)
    try:
        with p.open("w", encoding="ascii", newline="") as f:
            f.write(CSV_HEADER_COMMENT + "\n")
            f.write(",".join(csv_columns()) + "\n")
            np.savetxt(f, data, fmt="%.10g", delimiter=",")
    except OSError as exc:
        raise AnalysisError(f"cannot write {p}: {exc.strerror} (choose a writable path)") from exc
    return p


def is_pose_csv(path: str | Path) -> bool:
    """True when `path` starts with the pose CSV's comment line (as `write_csv` writes it)."""
    try:
        with Path(path).open("r", encoding="utf-8", errors="replace") as f:
            return f.readline().startswith(CSV_MAGIC)
    except OSError:
        return False


def read_csv(path: str | Path) -> PoseTrack:
    """Read a pose CSV written by `write_csv` back into a `PoseTrack`."""
    p = Path(path)
    try:
        with p.open("r", encoding="utf-8") as f:
            first = f.readline()
            header = f.readline().strip().split(",")
            if not first.startswith(CSV_MAGIC) or header != csv_columns():
                raise ReferenceFormatError(f"{p}: not a pose CSV (expected the header `bodypad export --csv` "
                                           "writes)")
            data = np.loadtxt(f, delimiter=",", ndmin=2)
    except OSError as exc:
        raise AnalysisError(f"cannot read {p}: {exc.strerror} (check the path)") from exc
    except ValueError as exc:
        raise ReferenceFormatError(f"{p}: not a pose CSV ({exc}); write one with `bodypad export --csv`") from exc
    if data.shape[0] == 0 or data.shape[1] != len(csv_columns()):
        raise ReferenceFormatError(f"{p}: a pose CSV with no rows or the wrong number of columns "
                                   "(write it again with `bodypad export --csv`)")
    n = data.shape[0]
    nj = len(JOINTS) * 3
    return PoseTrack(data[:, 0], data[:, 1:1 + nj].reshape(n, len(JOINTS), 3),
                     data[:, 1 + nj:].reshape(n, len(SEGMENTS), 4))
