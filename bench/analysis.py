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
   measure of bench/skeleton.py). Then ``bodypad run --correction`` on a biased setup: fps-demo
   (40 s) posed with a body configuration whose upper arms are 8 % too long and shins 5 % too short,
   a correction trained for that configuration on the tour scenario's truth; pelvis-relative joint
   RMSE against the truth before and after the correction stage, in the same run. A few minutes.

5. Run-time cost of the correction inside the pipeline: ``sim://fps-demo`` posed by fusion and
   skeleton with the correction stage after them (`bodypad.stages.pose_stages`), the pipeline's own
   per-stage latency of ``correction`` (p50/p99 per tick) beside the skeleton stage's.

6. With ``--gestures``: a learned gesture (issue 10). A right-hand wave (three sweeps, left, right,
   left; ``bench/scenarios/wave-examples.yaml``) is played with 5 seeds through the real pipeline
   (fusion and skeleton, calibrated by the scenario's calibration routine); the wave's window of
   each run (from the scenario's events, as a user marks it for ``bodypad learn-gesture``) is one
   example. The model is saved, and a profile declaring ``gestures: {wave: wave.npz}`` with one
   rule (``gesture.wave`` taps F5) runs as ``bodypad run`` builds it (`bodypad.stages.build_stages`)
   on new seeds of ``bench/scenarios/wave-test.yaml`` (4 waves at different tempos between a single
   swipe, a left-hand swipe, a raised hand and a lean) and of the distractor scenarios
   (``bench/scenarios``: idle-sway, walking-around, small-moves). Reported: accuracy (waves with a
   tap from their first sweep's start − 0.1 s to their last sweep's end + 1 s, over waves played),
   false triggers (every other tap) per minute of each scenario's whole run, calibration routine
   included, and the gesture features' cost per tick. ``--truth-poses`` uses the simulator's true
   pose instead of fusion and skeleton (for training and test), a reference. Several minutes.

Only the simulator is needed (no datasets).
Usage: python bench/analysis.py [--seed 0] [--pipeline] [--gestures [--test-seeds 5] [--truth-poses]] [--json]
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
from bodypad.analysis.export import write_bvh  # noqa: E402
from bodypad.analysis.track import PoseTrack  # noqa: E402
from bodypad.core import quat  # noqa: E402
from bodypad.core.skeleton import JOINTS, SEGMENT_INDEX, Skeleton  # noqa: E402
from bodypad.learned.correction import train_correction  # noqa: E402
from bodypad.learned.gestures import scripted_waves  # noqa: E402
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
    from bodypad.files.session import SessionWriter
    from bodypad.pipeline import Pipeline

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


SCENARIOS = Path(__file__).resolve().parent / "scenarios"
DISTRACTORS = ("idle-sway", "walking-around", "small-moves")
GESTURE_RATE_HZ = 100
#: A wave's example window: from this long before its first sweep to this long after its last, s.
WAVE_LEAD_S, WAVE_TAIL_S = 0.6, 0.2
#: A tap detects a wave from its first sweep's start minus EARLY_S to its last sweep's end plus LATE_S.
EARLY_S, LATE_S = 0.1, 1.0
PROFILE = """bodypad_profile: 1
name: wave
gestures: {wave: wave.npz}
rules:
  - name: wave
    when: {feature: gesture.wave}
    do: {key: f5}
"""


class Collect:
    """Stage that keeps what passes: calibrated poses (after the skeleton) or input events (before the output)."""

    name = "collect"

    def __init__(self) -> None:
        self.values: list = []

    def process(self, value):
        if isinstance(value, list):
            self.values += value
        elif getattr(value, "joint_m", None) is not None and getattr(value, "calibrated", True):
            self.values.append(value)
        return value

    def close(self) -> None:
        """Nothing held."""


def read_sim(scenario: str) -> list:
    """The scripted events of a bench scenario."""
    return open_source(f"sim://{SCENARIOS / scenario}.yaml?speed=max").simulation.events


def sim_url(scenario: str, seed: int, end_s: float | None = None) -> str:
    """The scenario played with `seed` at GESTURE_RATE_HZ until `end_s` (default: its end plus 2 s)."""
    from bodypad.sim.scenario import read_scenario

    path = SCENARIOS / f"{scenario}.yaml"
    end_s = read_scenario(path).scripted_s + 2.0 if end_s is None else end_s
    return f"sim://{path}?speed=max&seed={seed}&rate_hz={GESTURE_RATE_HZ}&duration_s={end_s:g}"


def learn_wave(seeds: range, truth: bool, out: Path) -> tuple[Path, float, int]:
    """Model file, threshold and window length (frames) of the wave learned from one run per seed."""
    from bodypad.learned.gestures import GestureModel, add_examples
    from bodypad.pipeline import Pipeline
    from bodypad.stages import pose_stages
    from bodypad.stages.truth import TruthPoseStage

    model = GestureModel()
    scripted = scripted_waves(read_sim("wave-examples"))
    for k, seed in enumerate(seeds):
        source = open_source(sim_url("wave-examples", seed, end_s=scripted[k][1] + 1.0))
        keep = Collect()
        stages = [TruthPoseStage(source.simulation)] if truth else pose_stages(calibrate=True)
        Pipeline(source, [*stages, keep]).run()
        track = PoseTrack.from_poses(keep.values)
        a, b = scripted_waves(source.simulation.events)[k]  # run k gives example k (each wave has its own tempo)
        add_examples(model, "wave", track, [(a - WAVE_LEAD_S, b + WAVE_TAIL_S)])
    model.fit()
    model.save(out)
    return out, model.thresholds["wave"], model.window_frames("wave")


def play_wave_profile(profile: Path, scenario: str, seed: int, truth: bool) -> dict[str, float]:
    """Waves played and detected, false taps and minutes, gesture feature cost, of one run of `profile`."""
    from bodypad.events import Press, Tap
    from bodypad.outputs import create_backend
    from bodypad.pipeline import Pipeline
    from bodypad.stages import build_stages

    source = open_source(sim_url(scenario, seed))
    stages = build_stages(source, str(profile), None, truth_skeleton=truth, backend=create_backend("record"))
    taps = Collect()
    stages.insert(len(stages) - 1, taps)
    summary = Pipeline(source, stages).run()
    times = [float(e.t_s) for e in taps.values if isinstance(e, Press | Tap) and e.target == "f5"]
    expected = scripted_waves(source.simulation.events)
    used = [False] * len(times)
    detected = 0
    for a, b in expected:
        for i, t in enumerate(times):
            if not used[i] and a - EARLY_S <= t <= b + LATE_S:
                used[i] = True
                detected += 1
                break
    features = next(s for s in stages if s.name == "features")
    cost = features.gestures.cost_ms()
    return {"expected": len(expected), "detected": detected, "false": used.count(False),
            "minutes": summary.source_s / 60.0, "p50_ms": cost["p50_ms"], "p99_ms": cost["p99_ms"]}


def gesture_benchmark(seed: int, test_seeds: int, truth: bool) -> tuple[list[list[object]], dict[str, object]]:
    with tempfile.TemporaryDirectory() as tmp:
        model_path, threshold, frames = learn_wave(range(seed + 1, seed + 6), truth, Path(tmp) / "wave.npz")
        profile = Path(tmp) / "wave.yaml"
        profile.write_text(PROFILE)
        runs = {name: [play_wave_profile(profile, name, seed + 100 + k, truth) for k in range(test_seeds)]
                for name in ("wave-test", *DISTRACTORS)}
    total = {name: {k: sum(r[k] for r in rs) for k in ("expected", "detected", "false", "minutes")}
             for name, rs in runs.items()}
    p50 = float(np.median([r["p50_ms"] for rs in runs.values() for r in rs]))
    p99 = float(max(r["p99_ms"] for rs in runs.values() for r in rs))
    wave = total["wave-test"]
    accuracy = wave["detected"] / max(wave["expected"], 1)
    poses = "simulator truth" if truth else "fusion + skeleton"
    rows: list[list[object]] = [
        [f"gesture ({poses}): examples / threshold / window frames", f"5 / {threshold:.3f} / {frames}"],
        [f"gesture: accuracy on wave-test ({test_seeds} seeds)",
         f"{accuracy:.2f} ({wave['detected']:.0f}/{wave['expected']:.0f})"],
    ]
    out: dict[str, object] = {"gesture_pose_source": "truth" if truth else "pipeline", "gesture_examples": 5,
                              "gesture_threshold": round(threshold, 4), "gesture_accuracy": round(accuracy, 4),
                              "gesture_detected": int(wave["detected"]), "gesture_expected": int(wave["expected"]),
                              "gesture_test_seeds": test_seeds}
    for name, t in total.items():
        per_min = t["false"] / t["minutes"]
        rows.append([f"gesture: false triggers on {name}, per minute ({t['minutes']:.1f} min)",
                     f"{per_min:.2f} ({t['false']:.0f})"])
        out[f"gesture_false_per_min_{name.replace('-', '_')}"] = round(per_min, 3)
    rows.append(["gesture features per tick p50 / p99, ms", f"{p50:.3f} / {p99:.3f}"])
    out.update(gesture_tick_p50_ms=round(p50, 4), gesture_tick_p99_ms=round(p99, 4))
    return rows, out


def correction_on_biased_pipeline(seed: int) -> tuple[float, float, int]:
    """(RMSE before, after mm, frames): `bodypad run --body WRONG --correction MODEL` on sim://fps-demo.

    The run's body configuration has WRONG_BODY's arm and shin lengths; the model is trained for it on
    the tour scenario's truth posed on those lengths (no mounting error: the pipeline calibrates
    mounting itself). Errors are pelvis-relative RMS 3-D joint errors against the truth over the
    calibrated poses, just before the correction stage and just after it (what the features see).
    """
    from bodypad.outputs import create_backend
    from bodypad.pipeline import Pipeline
    from bodypad.stages import build_stages

    truth = open_source("sim://tour?speed=max").simulation.truth(np.arange(0.0, 36.0, 0.05))
    model, _ = train_correction(WRONG_BODY.forward_kinematics(truth.pelvis_m, truth.segment_quat), truth.joint_m,
                                skeleton=WRONG_BODY, seed=seed)
    lengths = WRONG_BODY.lengths_m
    with tempfile.TemporaryDirectory() as tmp:
        body = Path(tmp) / "body.yaml"
        body.write_text(f"version: 1\nheight_m: 1.75\nlengths_m: {{upper_arm_m: {lengths['upper_arm_m']:.6f}, "
                        f"shin_m: {lengths['shin_m']:.6f}}}\n")
        path = model.save(Path(tmp) / "model.npz")
        source = open_source(f"sim://fps-demo?speed=max&duration_s=40&seed={seed + 7}")
        stages = build_stages(source, "fps", None, body=body, correction=path, backend=create_backend("record"))
        names = [s.name for s in stages]
        raw, seen = Collect(), Collect()
        stages.insert(names.index("correction"), raw)
        stages.insert(names.index("features") + 1, seen)
        Pipeline(source, stages).run()
    t = np.array([p.t_s for p in seen.values])
    at = source.simulation.truth(t).joint_m

    def rel(j: np.ndarray) -> np.ndarray:
        return j - j[:, :1]

    before = rmse(rel(np.array([p.joint_m for p in raw.values])), rel(at))
    after = rmse(rel(np.array([p.joint_m for p in seen.values])), rel(at))
    return before * 1000, after * 1000, len(t)


def correction_in_pipeline(model) -> tuple[dict[str, float], dict[str, float]]:
    """Pipeline latency summaries (correction, skeleton) of 6 s of sim://fps-demo with the correction stage."""
    from bodypad.pipeline import Pipeline
    from bodypad.stages import pose_stages

    stages = pose_stages(calibrate=False, correction=model)
    summary = Pipeline(open_source("sim://fps-demo?speed=max&duration_s=6"), stages).run().as_dict()
    return summary["latency"]["correction"], summary["latency"]["skeleton"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pipeline", action="store_true", help="also score the real pipeline (about a minute)")
    ap.add_argument("--gestures", action="store_true", help="also the learned-gesture benchmark (several minutes)")
    ap.add_argument("--test-seeds", type=int, default=5, help="new seeds per test scenario (default 5)")
    ap.add_argument("--truth-poses", action="store_true", help="gestures on the simulator's true pose")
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

    in_pipe, skel_pipe = correction_in_pipeline(model)

    pipeline_rows: list[list[object]] = []
    pipeline_json: dict[str, float] = {}
    if args.pipeline:
        compare_mm, direct_mm, frames = pipeline_vs_truth(args.seed)
        pipeline_rows = [["pipeline vs truth: compare RMSE, mm", compare_mm],
                         ["pipeline vs truth: pelvis-relative RMSE (no alignment), mm", direct_mm],
                         ["pipeline vs truth: calibrated frames", frames]]
        pipeline_json = {"pipeline_compare_rmse_mm": round(compare_mm, 3),
                         "pipeline_pelvis_relative_rmse_mm": round(direct_mm, 3), "pipeline_frames": frames}
        b_mm, a_mm, n = correction_on_biased_pipeline(args.seed)
        pipeline_rows += [["pipeline, biased body, --correction: RMSE before / after, mm",
                           f"{b_mm:.1f} / {a_mm:.1f} ({b_mm / a_mm:.2f}x, {n} frames)"]]
        pipeline_json.update(pipeline_biased_before_mm=round(b_mm, 3), pipeline_biased_after_mm=round(a_mm, 3),
                             pipeline_biased_factor=round(b_mm / a_mm, 3))
    gesture_rows: list[list[object]] = []
    gesture_json: dict[str, object] = {}
    if args.gestures:
        gesture_rows, gesture_json = gesture_benchmark(args.seed, args.test_seeds, args.truth_poses)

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
        ["in the pipeline: correction stage p50 / p99 per tick, ms",
         f"{in_pipe['p50_ms']:.3f} / {in_pipe['p99_ms']:.3f}"],
        ["in the pipeline: skeleton stage p50 / p99 per tick, ms",
         f"{skel_pipe['p50_ms']:.3f} / {skel_pipe['p99_ms']:.3f}"],
        ["BVH export, µs per frame", bvh_us],
        ["compare: recovered offset, ms (true 373)", cmp.lag_s * 1000],
        ["compare: noisy joint RMSE, mm (expected 8.66)", cmp.rmse_m["left_wrist"] * 1000],
        ["compare: run time, s", compare_s],
    ] + gesture_rows)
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
            "pipeline_correction_p50_ms": in_pipe["p50_ms"], "pipeline_correction_p99_ms": in_pipe["p99_ms"],
            "pipeline_skeleton_p50_ms": skel_pipe["p50_ms"], **gesture_json,
        })
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
