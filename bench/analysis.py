"""The analysis tools measured: learned correction (paper Algorithm 1) and comparison on simulated data.

1. Correction: a biased setup (upper arms 8 % too long, shins 5 % too short, three boards mounted
   8° off) posed from the simulator's true segment orientations, trained against the true joints
   on the tour, fps-demo and flight-demo scenarios (20 Hz frames), scored on slides-demo (never seen
   in training): RMS 3-D joint error before and after, and the factor. An unbiased setup (the truth
   plus 3 mm white noise) is trained the same way: the correction must not make it worse.
2. Run-time cost of applying the correction: one frame at a time (as `CorrectionStage` does in the
   pipeline; p50/p99 over every frame) and as one batch; and writing a BVH.
3. Compare: the truth against a copy shifted by 0.373 s, moved rigidly and with 5 mm noise on one
   joint: recovered offset and that joint's RMSE (expected 5·√3 = 8.66 mm).

4. With ``--pipeline``: the real pipeline (fusion + skeleton stage, calibrated by its own procedure)
   on ``sim://calibration`` (30 s, MPU-6050 noise, random mounting) recorded to a session and posed
   by `poses_from_session`, against the simulator's truth: `compare`'s RMSE over every joint, and
   independently the RMS pelvis-relative joint error at the same times without any alignment (the
   measure of bench/skeleton.py). About a minute.

Only the simulator is needed (no datasets). Usage: python bench/analysis.py [--seed 0] [--pipeline] [--json]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import emit_json, print_table  # noqa: E402
from bodypad.analysis.compare import Reference, compare  # noqa: E402
from bodypad.analysis.correction import train_correction  # noqa: E402
from bodypad.analysis.export import write_bvh  # noqa: E402
from bodypad.analysis.track import PoseTrack  # noqa: E402
from bodypad.core import quat  # noqa: E402
from bodypad.core.skeleton import JOINTS, SEGMENT_INDEX, Skeleton  # noqa: E402
from bodypad.transports import open_source  # noqa: E402

TRUE_BODY = Skeleton.from_height(1.75)
WRONG_BODY = Skeleton.from_height(1.75, upper_arm_m=TRUE_BODY.lengths_m["upper_arm_m"] * 1.08,
                                  shin_m=TRUE_BODY.lengths_m["shin_m"] * 0.95)
MOUNT_ERROR = quat.from_axis_angle([0.3, 1.0, 0.2], np.radians(8.0))
SCENES = (("tour", 36.0), ("fps-demo", 30.0), ("flight-demo", 30.0), ("slides-demo", 20.0))


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=-1))))


def biased(truth) -> np.ndarray:
    q = truth.segment_quat.copy()
    for s in ("left_forearm", "right_forearm", "left_thigh"):
        q[:, SEGMENT_INDEX[s]] = quat.multiply(q[:, SEGMENT_INDEX[s]], MOUNT_ERROR)
    return WRONG_BODY.forward_kinematics(truth.pelvis_m, q)


def pipeline_vs_truth(seed: int) -> tuple[float, float, int]:
    """(compare RMSE mm, pelvis-relative RMSE mm, frames) of the real pipeline on sim://calibration."""
    from bodypad.analysis.track import poses_from_session
    from bodypad.pipeline import Pipeline
    from bodypad.recording import SessionWriter

    url = f"sim://calibration?speed=max&duration_s=30&seed={seed}&mount=random&noise=mpu6050"
    source = open_source(url)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "calibration.bpr"
        Pipeline(source, [], recorder=SessionWriter(path, source_url=url)).run()
        track = PoseTrack.from_poses(poses_from_session(path, calibrate=True, calibrated_only=True))
    sim = source.simulation
    truth = PoseTrack.from_truth(sim.truth(np.arange(0.0, 30.0, 0.005)))
    result = compare(track, Reference.from_track(truth), max_lag_s=0.5)
    at = sim.truth(track.t_s).joint_m
    direct = rmse(track.joint_m - track.joint_m[:, :1], at - at[:, :1])
    return result.overall_rmse_m * 1000, direct * 1000, len(track)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pipeline", action="store_true", help="also score the real pipeline (about a minute)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    truths = {n: open_source(f"sim://{n}?speed=max").simulation.truth(np.arange(0.0, s, 0.05)) for n, s in SCENES}
    train_names = ("tour", "fps-demo", "flight-demo")
    x = np.concatenate([biased(truths[n]) for n in train_names])
    y = np.concatenate([truths[n].joint_m for n in train_names])
    model, report = train_correction(x, y, skeleton=TRUE_BODY, seed=args.seed)
    xt, yt = biased(truths["slides-demo"]), truths["slides-demo"].joint_m
    before, after = rmse(xt, yt), rmse(model.apply(xt), yt)

    rng = np.random.default_rng(args.seed)
    xu = y + rng.normal(0.0, 0.003, y.shape)
    umodel, ureport = train_correction(xu, y, seed=args.seed)
    xut = yt + rng.normal(0.0, 0.003, yt.shape)
    u_before, u_after = rmse(xut, yt), rmse(umodel.apply(xut), yt)

    per_frame = []
    for k in range(len(xt)):
        t0 = time.perf_counter()
        model.apply(xt[k])
        per_frame.append(time.perf_counter() - t0)
    per_frame_us = np.array(per_frame) * 1e6
    t0 = time.perf_counter()
    model.apply(xt)
    batch_us = (time.perf_counter() - t0) / len(xt) * 1e6

    track = PoseTrack.from_truth(truths["tour"])
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_bvh(track, Path(tmp) / "tour.bvh", TRUE_BODY)
        bvh_us = (time.perf_counter() - t0) / len(track) * 1e6

    sim = open_source("sim://fps-demo?speed=max").simulation
    mine = PoseTrack.from_truth(sim.truth(np.arange(0.0, 8.0, 0.01)))
    tau = np.arange(0.0, 7.0, 0.01) + 0.0021
    ref = sim.truth(tau + 0.373).joint_m.copy()
    ref[:, JOINTS.index("left_wrist")] += rng.normal(0.0, 0.005, (len(tau), 3))
    rot = quat.to_matrix(quat.from_axis_angle([0.2, -0.4, 1.0], 2.1))
    t0 = time.perf_counter()
    cmp = compare(mine, Reference(tau, (ref - [1.5, -0.7, 0.25]) @ rot))
    compare_s = time.perf_counter() - t0

    pipeline_rows: list[list[object]] = []
    pipeline_json: dict[str, float] = {}
    if args.pipeline:
        compare_mm, direct_mm, frames = pipeline_vs_truth(args.seed)
        pipeline_rows = [["pipeline vs truth: compare RMSE, mm", compare_mm],
                         ["pipeline vs truth: pelvis-relative RMSE (no alignment), mm", direct_mm],
                         ["pipeline vs truth: calibrated frames", frames]]
        pipeline_json = {"pipeline_compare_rmse_mm": round(compare_mm, 3),
                         "pipeline_pelvis_relative_rmse_mm": round(direct_mm, 3), "pipeline_frames": frames}

    print_table(["measure", "value"], pipeline_rows + [
        ["correction: held-out RMSE before, mm", before * 1000],
        ["correction: held-out RMSE after, mm", after * 1000],
        ["correction: held-out factor", before / after],
        ["correction: validation factor", report.factor],
        ["correction: epochs (best)", f"{report.epochs} ({report.best_epoch})"],
        ["correction: training time, s", report.seconds],
        ["unbiased: held-out RMSE before / after, mm", f"{u_before * 1000:.2f} / {u_after * 1000:.2f}"],
        ["apply one frame p50 / p99, µs", f"{np.percentile(per_frame_us, 50):.1f} / "
                                          f"{np.percentile(per_frame_us, 99):.1f}"],
        ["apply in a batch, µs per frame", batch_us],
        ["BVH export, µs per frame", bvh_us],
        ["compare: recovered offset, ms (true 373)", cmp.lag_s * 1000],
        ["compare: noisy joint RMSE, mm (expected 8.66)", cmp.rmse_m["left_wrist"] * 1000],
        ["compare: run time, s", compare_s],
    ])
    if args.json:
        emit_json({
            "correction_heldout_before_mm": round(before * 1000, 3),
            "correction_heldout_after_mm": round(after * 1000, 3),
            "correction_heldout_factor": round(before / after, 3), "correction_val_factor": round(report.factor, 3),
            "correction_epochs": report.epochs, "correction_train_s": round(report.seconds, 3),
            "unbiased_heldout_before_mm": round(u_before * 1000, 3),
            "unbiased_heldout_after_mm": round(u_after * 1000, 3),
            "apply_frame_p50_us": round(float(np.percentile(per_frame_us, 50)), 2),
            "apply_frame_p99_us": round(float(np.percentile(per_frame_us, 99)), 2),
            "apply_batch_us_per_frame": round(batch_us, 3), "bvh_export_us_per_frame": round(bvh_us, 3),
            "compare_lag_ms": round(cmp.lag_s * 1000, 3), "compare_noisy_joint_rmse_mm": round(
                cmp.rmse_m["left_wrist"] * 1000, 3), "compare_s": round(compare_s, 3), **pipeline_json,
        })
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
