"""Skeleton accuracy: real motion (CMU BVH) with simulated sensors, calibrated by bodypad's own procedure.

For each clip in ``$BODYPAD_DATA/cmu_bvh``: the simulator plays the built-in ``calibration`` scenario
(N-pose, T-pose, a few steps) and then blends into the clip (1 s), with MPU-6050 noise and bias,
randomly mounted sensors and the fusion stage's default filter; the skeleton stage calibrates from
the prefix and then reconstructs the clip. Reported per clip: mean and max joint position error (cm)
after removing the root's offset (joints relative to the pelvis), and the root's drift per metre
walked (cm/m, horizontal end-point error of the pelvis over the clip's horizontal path length).

Not done yet: the "steps" (gaitmap, mobgap via the CSV import and replay://) and "qmt" parts; they
are reported as skipped. Usage: ``python bench/skeleton.py [--json] [--clips 131_01,...]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, emit_json, print_table  # noqa: E402
from bodypad.core import quat as Q  # noqa: E402
from bodypad.pipeline import Pipeline  # noqa: E402
from bodypad.sim.motion import Pose  # noqa: E402
from bodypad.sim.retarget import load_bvh_motion  # noqa: E402
from bodypad.sim.scenario import load_scenario  # noqa: E402
from bodypad.sim.simulation import Simulation  # noqa: E402
from bodypad.stages.fusion import FusionStage  # noqa: E402
from bodypad.stages.skeleton import SkeletonStage  # noqa: E402
from bodypad.transports import open_source  # noqa: E402

PREFIX_S = 22.0
BLEND_S = 1.0


def _slerp(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -b, b)
    rel = Q.to_rotvec(Q.multiply(b, Q.conjugate(a)))
    return Q.multiply(Q.from_rotvec(rel * w[..., None]), a)


class PrefixedMotion:
    """The calibration scenario for `PREFIX_S` seconds, then the clip (blended in over `BLEND_S`)."""

    def __init__(self, prefix, clip) -> None:
        self.prefix, self.clip = prefix, clip
        self.skeleton = clip.skeleton
        self.duration_s = PREFIX_S + clip.duration_s
        self.events = []
        self.heel_strikes_s = {k: v + PREFIX_S for k, v in clip.heel_strikes_s.items()}
        end = prefix.pose(np.array([PREFIX_S]))
        start = clip.pose(np.array([0.0]))
        self._shift = end.pelvis_m[0] - start.pelvis_m[0]
        self._shift[2] = 0.0

    def pose(self, t_s: np.ndarray) -> Pose:
        t = np.asarray(t_s, dtype=np.float64)
        a = self.prefix.pose(np.minimum(t, PREFIX_S))
        b = self.clip.pose(np.clip(t - PREFIX_S, 0.0, None))
        w = np.clip((t - PREFIX_S) / BLEND_S, 0.0, 1.0)
        w = w * w * (3 - 2 * w)
        pelvis = (1 - w)[:, None] * a.pelvis_m + w[:, None] * (b.pelvis_m + self._shift)
        quats = _slerp(a.segment_quat, b.segment_quat, np.broadcast_to(w[:, None], a.segment_quat.shape[:2]))
        return Pose(pelvis, quats)


class Keep:
    name = "keep"

    def __init__(self) -> None:
        self.poses = []

    def process(self, value):
        if value.calibrated:
            self.poses.append(value)
        return value

    def close(self) -> None:
        pass


def run_clip(path: Path, seed: int = 0) -> dict[str, float]:
    clip = load_bvh_motion(path, height_m=1.75)
    prefix = load_scenario("calibration", seed=seed, height_m=1.75)
    motion = PrefixedMotion(prefix, clip)
    source = open_source(f"sim://calibration?speed=max&mount=random&seed={seed}&noise=mpu6050")
    source.motion = motion
    source.simulation = Simulation(motion, rate_hz=source.rate_hz, n_sensors=10, noise="mpu6050", seed=seed,
                                   mount="random")
    source.duration_s = motion.duration_s
    stage, keep = SkeletonStage(), Keep()
    stage.calibrate()
    Pipeline(source, [FusionStage(), stage, keep]).run()
    poses = [p for p in keep.poses if p.t_s >= PREFIX_S + BLEND_S]
    if not poses:
        raise RuntimeError(f"{path.name}: calibration did not finish ({stage.calibration_message})")
    t = np.array([p.t_s for p in poses])
    joints = np.array([p.joint_m for p in poses])
    truth = source.simulation.truth(t)
    err = np.linalg.norm((joints - joints[:, :1]) - (truth.joint_m - truth.joint_m[:, :1]), axis=-1)
    true_xy = truth.pelvis_m[:, :2]
    path_m = float(np.sum(np.linalg.norm(np.diff(true_xy, axis=0), axis=1)))
    drift = (joints[-1, 0, :2] - joints[0, 0, :2]) - (true_xy[-1] - true_xy[0])
    return {"mean_cm": round(float(err.mean() * 100), 2), "max_cm": round(float(err.max() * 100), 2),
            "root_drift_cm_per_m": round(float(np.linalg.norm(drift) * 100 / path_m), 1) if path_m > 0.5 else None,
            "path_m": round(path_m, 2)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--clips", default=None, help="comma-separated clip names (default: every .bvh)")
    args = ap.parse_args()
    folder = data_dir() / "cmu_bvh"
    result: dict = {"bvh": {}, "steps": {}, "qmt": {}}
    if not folder.is_dir():
        print(f"skipping bvh: {folder} not found (set BODYPAD_DATA)")
    else:
        names = args.clips.split(",") if args.clips else sorted(p.stem for p in folder.glob("*.bvh"))
        for name in names:
            result["bvh"][name] = run_clip(folder / f"{name}.bvh")
        print_table(["clip", "mean cm", "max cm", "root drift cm/m", "path m"],
                    [[k, v["mean_cm"], v["max_cm"], v["root_drift_cm_per_m"], v["path_m"]]
                     for k, v in result["bvh"].items()])
    print("skipping steps (gaitmap, mobgap) and qmt: not implemented in this benchmark yet")
    if args.json:
        emit_json(result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
