"""Skeleton accuracy: real motion with simulated sensors (bvh), real step detection (steps), real full body (qmt).

``bvh``: for each clip in ``$BODYPAD_DATA/cmu_bvh`` the simulator plays the built-in ``calibration``
scenario (N-pose, T-pose, a few steps) and then blends into the clip (1 s), with MPU-6050 noise and
bias, randomly mounted sensors and the fusion stage's default filter; the skeleton stage calibrates
from the prefix and then reconstructs the clip. Reported per clip: mean and max joint position error
(cm) after removing the root's offset (joints relative to the pelvis), and the root's drift per metre
walked (cm/m, horizontal end-point error of the pelvis over the clip's horizontal path length).

``steps``: real IMU recordings converted to the documented CSV import layout (docs/recording.md, in a
temporary directory) and played through ``replay://`` into the fusion and skeleton stages, the path a
user's own data takes; the initial contacts are the heel strikes in the poses' gait.

- ``gaitmap``: ``gaitmap/example_data/imu_sample.csv`` (two foot IMUs, 204.8 Hz, already in gaitmap's
  foot sensor frame x to the toe, y left, z up = bodypad's foot site frame, so mount ``+X+Y+Z`` and no
  calibration) with a body configuration of two foot sensors; truth: the mocap initial contacts ``ic``
  of ``stride_events_sample.csv`` (IMU samples / 204.8 Hz). Scored per foot inside the labelled strides
  (the union of their [start, end]): the strides of the 2 x 20 m walk leave out each walk's first step
  from standing, the turn and the last step, which have no mocap label.
- ``mobgap_test5`` / ``mobgap_test11``: the lower-back recordings of ``mobgap/csv`` (straight walks;
  simulated daily activities), one sensor on the ``pelvis`` site; truth: the INDIP initial contacts
  (INDIP covers the whole daily-activities course, the optical system only its capture volume;
  HA_002 Test5 Trial1 has no reference bout and is left out). Scored inside the INDIP micro walking
  bouts (± the match tolerance), aggregated over the trials of each test (per-trial figures in the
  table). ``side_accuracy``: matched contacts given the INDIP side.

A detection matches the nearest unmatched reference contact within ``MATCH_TOLERANCE_S`` (±0.1 s);
precision = matched / detections scored, recall = matched / reference contacts, F1, and the median and
95th percentile of |timing error| of the matches (ms). With ``--reference-python`` (an interpreter with
gaitmap + gaitmap_mad and mobgap, see bench/skeleton_reference.py) their detectors run on the same data
(gaitmap: BarthDtw + RamppEventDetection; mobgap: IcdIonescu per INDIP bout) and are scored the same way.

``qmt``: ``qmt_full_body/full_body_example_data.mat`` (16 IMUs, 100 Hz) as CSV, 13 sensors on the
segments and sites bodypad has (feet, shins, thighs, pelvis = "hip", chest = "upper_back", head, upper
arms, forearms). The recording starts standing still (t = 40-45 s: thighs, shins and arms vertical);
the still part at 60-80 s is seated (the thighs' accelerometers point 80° away from their standing
direction), so it cannot be an N-pose. The calibration procedure captures the N-pose at the start and
resolves headings from the motion that follows (sitting down flexes the thighs, the walking); a second
replay from the same point runs with that calibration (as ``bodypad calibrate`` then ``bodypad run
--calibration``). Reported:
``bone_length_std_mm`` the largest over bones of the standard deviation of the distance between a
bone's two joints (a rigid model: ~0); ``stance_foot_height_cm`` the standard deviation of the
ankles' heights over the (frame, leg) pairs the gait calls stance, from t = 90 s (locomotion);
``rom_flagged_frac`` the fraction of calibrated frames with any segment outside its range of motion.

Usage: ``python bench/skeleton.py [--json] [--parts bvh,steps,qmt] [--clips 131_01,...]
[--reference-python PATH]``.
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.io import loadmat

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, emit_json, print_table  # noqa: E402
from bodypad.core import quat as Q  # noqa: E402
from bodypad.core.calibration import CalibrationParams  # noqa: E402
from bodypad.core.frames import Mount  # noqa: E402
from bodypad.core.skeleton import JOINT_INDEX, SEGMENT_CHILD_JOINT, SEGMENT_PARENT_JOINT  # noqa: E402
from bodypad.files.body_config import BodyConfig, SensorBinding  # noqa: E402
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
    """Last pipeline stage: keeps the poses (only the calibrated ones when `calibrated_only`)."""

    name = "keep"

    def __init__(self, calibrated_only: bool = True) -> None:
        self.poses = []
        self.calibrated_only = calibrated_only

    def process(self, value):
        if value.calibrated or not self.calibrated_only:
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


# --- steps -----------------------------------------------------------------------------------------

#: A detection matches a reference contact this close (s).
MATCH_TOLERANCE_S = 0.1
#: A looser tolerance (s) also reported as ``f1_250ms``: a detector with a constant bias near 0.1 s
#: (mobgap's IcdIonescu runs about 90 ms early on these trials) is still compared on its detections.
LOOSE_TOLERANCE_S = 0.25
GAITMAP_RATE_HZ = 204.8
QMT_START_S = 40.0
QMT_LOCOMOTION_S = 90.0


def write_import_csv(path: Path, t_s: np.ndarray, sensors: dict[str, tuple[np.ndarray, str, np.ndarray, str]]) -> None:
    """The CSV import layout (docs/recording.md): ``t_s`` then NAME.acc_x_UNIT ... NAME.gyr_z_UNIT per sensor.

    `sensors`: name -> (acc (N, 3), acc unit, gyr (N, 3), gyr unit); ids follow the order given.
    """
    header = ["t_s"]
    cols = [t_s[:, None]]
    for name, (acc, acc_unit, gyr, gyr_unit) in sensors.items():
        header += [f"{name}.acc_{a}_{acc_unit}" for a in "xyz"] + [f"{name}.gyr_{a}_{gyr_unit}" for a in "xyz"]
        cols += [acc, gyr]
    np.savetxt(path, np.hstack(cols), delimiter=",", header=",".join(header), comments="", fmt="%.7g")


def replay(url: str, body: BodyConfig, calibration=None, calibrate: CalibrationParams | None = None):
    """Play `url` through fusion and the skeleton stage; the stage and every pose."""
    stage, keep = SkeletonStage(body, calibration), Keep(calibrated_only=False)
    if calibrate is not None:
        stage.calibrate(calibrate)
    Pipeline(open_source(url), [FusionStage(mounts=body.mounts), stage, keep]).run()
    return stage, keep.poses


def strikes_of(poses) -> dict[str, np.ndarray]:
    return {side: np.array(sorted(t for p in poses if p.gait is not None for t in getattr(p.gait, side).heel_strikes_s))
            for side in ("left", "right")}


def match(detected: np.ndarray, reference: np.ndarray, tol_s: float = MATCH_TOLERANCE_S) -> list[tuple[int, int]]:
    """(detected index, reference index) pairs: closest pairs first, each used once, within `tol_s`."""
    if detected.size == 0 or reference.size == 0:
        return []
    d = np.abs(detected[:, None] - reference[None, :])
    pairs = []
    used_d, used_r = set(), set()
    for k in np.argsort(d, axis=None):
        i, j = divmod(int(k), reference.size)
        if d[i, j] > tol_s:
            break
        if i not in used_d and j not in used_r:
            used_d.add(i)
            used_r.add(j)
            pairs.append((i, j))
    return pairs


def score(counts: list[tuple[int, int, list[float]]]) -> dict[str, float]:
    """(detections scored, reference contacts, |errors| s of the matches) per recording -> the figures."""
    n_det = sum(c[0] for c in counts)
    n_ref = sum(c[1] for c in counts)
    err_ms = np.array([e for c in counts for e in c[2]]) * 1000.0
    tp = err_ms.size
    precision = tp / n_det if n_det else 0.0
    recall = tp / n_ref if n_ref else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return {"precision": round(precision, 3), "recall": round(recall, 3), "f1": round(f1, 3),
            "median_ms": round(float(np.median(err_ms)), 1) if tp else None,
            "p95_ms": round(float(np.percentile(err_ms, 95)), 1) if tp else None,
            "n_reference": n_ref, "n_detected": n_det}


def count_in(detected: np.ndarray, reference: np.ndarray, regions: list[tuple[float, float]],
             tol_s: float = MATCH_TOLERANCE_S):
    """Score `detected` inside `regions` against `reference`: (n scored, n reference, |errors| s, pairs),
    pairs as (index into `detected`, index into `reference`)."""
    keep = np.array([i for i, t in enumerate(detected) if any(a <= t <= b for a, b in regions)], dtype=int)
    pairs = [(int(keep[i]), j) for i, j in match(detected[keep], reference, tol_s)]
    return keep.size, reference.size, [abs(detected[i] - reference[j]) for i, j in pairs], pairs


def gaitmap_data(folder: Path):
    raw = np.genfromtxt(folder / "imu_sample.csv", delimiter=",", skip_header=2)
    with open(folder / "imu_sample.csv") as f:
        sensors_row, axes_row = (next(f).strip().split(",") for _ in range(2))
    col = {(s, a): i for i, (s, a) in enumerate(zip(sensors_row, axes_row, strict=True))}
    t = raw[:, 0] / GAITMAP_RATE_HZ
    sig = {side: (raw[:, [col[(f"{side}_sensor", f"acc_{a}")] for a in "xyz"]],
                  raw[:, [col[(f"{side}_sensor", f"gyr_{a}")] for a in "xyz"]]) for side in ("left", "right")}
    with open(folder / "stride_events_sample.csv") as f:
        rows = list(csv.DictReader(f))
    ref = {side: np.array(sorted(float(r["ic"]) / GAITMAP_RATE_HZ for r in rows if r["foot"] == side))
           for side in ("left", "right")}
    regions = {side: [(float(r["start"]) / GAITMAP_RATE_HZ, float(r["end"]) / GAITMAP_RATE_HZ)
                      for r in rows if r["foot"] == side] for side in ("left", "right")}
    return t, sig, ref, regions


def run_reference(python: str | None, *args: str) -> dict | None:
    if python is None:
        return None
    script = Path(__file__).resolve().parent / "skeleton_reference.py"
    out = subprocess.run([python, str(script), *args], capture_output=True, text=True, timeout=900)
    if out.returncode != 0 or not out.stdout.strip():
        print(f"reference run failed ({' '.join(args[:1])}): {out.stderr.strip().splitlines()[-1:]}")
        return None
    return json.loads(out.stdout.strip().splitlines()[-1])


def steps_gaitmap(tmp: Path, reference_python: str | None) -> tuple[dict, dict | None]:
    folder = data_dir() / "gaitmap" / "example_data"
    t, sig, ref, regions = gaitmap_data(folder)
    path = tmp / "gaitmap_feet.csv"
    write_import_csv(path, t, {f"{side}_foot": (acc, "m_s2", gyr, "deg_s") for side, (acc, gyr) in sig.items()})
    body = BodyConfig(sensors=(SensorBinding(0, "left_foot", Mount.parse("+X+Y+Z")),
                               SensorBinding(1, "right_foot", Mount.parse("+X+Y+Z"))), pelvis="fixed")
    # acc peaks at heel strike reach 16.1 g: announce a 32 g range so nothing clips
    _, poses = replay(f"replay://{path}?speed=max&tick_ms=0&acc_range_g=32", body)
    found = strikes_of(poses)

    def figures(det: dict[str, np.ndarray]) -> dict:
        out = score([count_in(det[s], ref[s], regions[s])[:3] for s in ("left", "right")])
        out["f1_250ms"] = score([count_in(det[s], ref[s], regions[s], LOOSE_TOLERANCE_S)[:3]
                                 for s in ("left", "right")])["f1"]
        return out

    theirs = run_reference(reference_python, "gaitmap", str(folder / "imu_sample.csv"))
    return figures(found), (figures({s: np.array(theirs[s]) for s in theirs}) if theirs is not None else None)


def mobgap_recordings(folder: Path):
    """(name, test, imu csv path, INDIP contacts (t, side) list, INDIP bouts) per recording with a reference."""
    out = []
    for imu in sorted(folder.glob("*_lowerback_imu.csv")):
        with open(str(imu).replace("_lowerback_imu.csv", "_reference_events.csv")) as f:
            rows = [r for r in csv.DictReader(f) if r["system"] == "INDIP"]
        ics = [(float(r["t_s"]), r["side"].lower()) for r in rows if r["event"] == "initial_contact"]
        bouts = sorted({(float(r["wb_start_s"]), float(r["wb_end_s"])) for r in rows})
        if ics:
            name = imu.name.replace("_lowerback_imu.csv", "")
            out.append((name, "test11" if "Test11" in name else "test5", imu, ics, bouts))
    return out


def steps_mobgap(tmp: Path, reference_python: str | None) -> tuple[dict, dict, list]:
    folder = data_dir() / "mobgap" / "csv"
    body = BodyConfig(sensors=(SensorBinding(0, "pelvis"),), pelvis="sensor")
    per_test: dict[str, list] = {}
    per_test_ref: dict[str, list] = {}
    loose: dict[str, list] = {}
    loose_ref: dict[str, list] = {}
    side_ok: dict[str, list[int]] = {}
    rows = []
    for name, test, imu, ics, bouts in mobgap_recordings(folder):
        d = np.genfromtxt(imu, delimiter=",", names=True)
        path = tmp / f"{name}.csv"
        write_import_csv(path, d["t_s"], {"lower_back": (
            np.column_stack([d[f"acc_{a}_g"] for a in "xyz"]), "g",
            np.column_stack([d[f"gyr_{a}_dps"] for a in "xyz"]), "deg_s")})
        _, poses = replay(f"replay://{path}?speed=max&tick_ms=0", body)
        found = strikes_of(poses)
        det = sorted((t, side) for side in ("left", "right") for t in found[side])
        det_t = np.array([t for t, _ in det])
        ref_t = np.array([t for t, _ in ics])
        regions = [(a - MATCH_TOLERANCE_S, b + MATCH_TOLERANCE_S) for a, b in bouts]
        n_det, n_ref, errs, pairs = count_in(det_t, ref_t, regions)
        ok = [int(det[i][1] == ics[j][1]) for i, j in pairs]
        side_ok.setdefault(test, []).extend(ok)
        per_test.setdefault(test, []).append((n_det, n_ref, errs))
        loose.setdefault(test, []).append(count_in(det_t, ref_t, regions, LOOSE_TOLERANCE_S)[:3])
        row = score([(n_det, n_ref, errs)])
        theirs = run_reference(reference_python, "mobgap", str(imu), json.dumps(bouts))
        if theirs is not None:
            their_t = np.array(theirs["ic"])
            c = count_in(their_t, ref_t, regions)[:3]
            per_test_ref.setdefault(test, []).append(c)
            loose_ref.setdefault(test, []).append(count_in(their_t, ref_t, regions, LOOSE_TOLERANCE_S)[:3])
            row["reference_f1"] = score([c])["f1"]
        rows.append((name, row, round(float(np.mean(ok)), 3) if ok else None))
    ours = {}
    for test, counts in per_test.items():
        ours[f"mobgap_{test}"] = score(counts)
        ours[f"mobgap_{test}"]["side_accuracy"] = round(float(np.mean(side_ok[test])), 3) if side_ok[test] else None
        ours[f"mobgap_{test}"]["f1_250ms"] = score(loose[test])["f1"]
    theirs = {f"mobgap_{test}": {**score(c), "f1_250ms": score(loose_ref[test])["f1"]}
              for test, c in per_test_ref.items()}
    return ours, theirs, rows


# --- qmt ---------------------------------------------------------------------------------------------

#: qmt segment -> bodypad segment or site, in sensor-id order.
QMT_SENSORS = {
    "upper_back": "chest", "head": "head", "upper_arm_left": "left_upper_arm", "upper_arm_right": "right_upper_arm",
    "forearm_left": "left_forearm", "forearm_right": "right_forearm", "upper_leg_left": "left_thigh",
    "upper_leg_right": "right_thigh", "lower_leg_left": "left_shin", "lower_leg_right": "right_shin",
    "hip": "pelvis", "foot_left": "left_foot", "foot_right": "right_foot",
}


def run_qmt(tmp: Path) -> dict:
    mat = loadmat(data_dir() / "qmt_full_body" / "full_body_example_data.mat", squeeze_me=True, struct_as_record=False)
    t = np.asarray(mat["t"], dtype=float)
    path = tmp / "qmt.csv"
    write_import_csv(path, t, {name: (mat[name].acc, "m_s2", mat[name].gyr, "rad_s") for name in QMT_SENSORS})
    body = BodyConfig(sensors=tuple(SensorBinding(i, seg) for i, seg in enumerate(QMT_SENSORS.values())),
                      pelvis="sensor")
    url = f"replay://{path}?speed=max&tick_ms=0&start_s={QMT_START_S - t[0]:g}"
    stage, _ = replay(url, body, calibrate=CalibrationParams(countdown_s=0.0, motion_max_s=45.0))
    cal = stage.calibration
    if cal is None:
        raise RuntimeError(f"qmt: calibration did not finish ({stage.calibration_message})")
    print(f"qmt calibration: {stage.calibration_message} (done at t = {cal.t_s:.1f} s)")
    stage, poses = replay(url, body, calibration=cal)
    poses = [p for p in poses if p.calibrated]
    joints = np.array([p.joint_m for p in poses])
    bone = np.linalg.norm(joints[:, SEGMENT_CHILD_JOINT] - joints[:, SEGMENT_PARENT_JOINT], axis=-1)
    heights = [p.joint_m[JOINT_INDEX[f"{side}_ankle"], 2] for p in poses if p.t_s >= QMT_LOCOMOTION_S and p.gait
               for side in ("left", "right") if getattr(p.gait, side).phase == "stance"]
    flagged = np.array([bool(np.any(p.rom_flagged)) for p in poses])
    steps = sum(len(s) for s in strikes_of([p for p in poses if p.t_s >= QMT_LOCOMOTION_S]).values())
    print(f"qmt: {len(poses)} calibrated frames, {steps} heel strikes from t = {QMT_LOCOMOTION_S:g} s, "
          f"ROM warnings: {stage.status()['rom_warnings'][:3]}")
    return {"bone_length_std_mm": round(float(bone.std(axis=0).max() * 1000), 3),
            "stance_foot_height_cm": round(float(np.std(heights) * 100), 2) if heights else None,
            "rom_flagged_frac": round(float(flagged.mean()), 4)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--parts", default="bvh,steps,qmt", help="comma-separated parts: bvh, steps, qmt (default all)")
    ap.add_argument("--clips", default=None, help="comma-separated clip names (default: every .bvh)")
    ap.add_argument("--reference-python", default=None,
                    help="a Python with gaitmap + gaitmap_mad and mobgap (bench/skeleton_reference.py) to run them too")
    args = ap.parse_args()
    parts = [p.strip() for p in args.parts.split(",") if p.strip()]
    unknown = sorted(set(parts) - {"bvh", "steps", "qmt"})
    if unknown:
        print(f"skeleton bench: unknown part(s) {', '.join(unknown)}; choose from bvh, steps, qmt", file=sys.stderr)
        return 2
    result: dict = {"bvh": {}, "steps": {}, "qmt": {}}
    if "bvh" in parts:
        run_bvh(args.clips, result)
    with tempfile.TemporaryDirectory(prefix="bodypad-skeleton-bench-") as tmp:
        if "steps" in parts:
            run_steps(Path(tmp), args.reference_python, result)
        if "qmt" in parts:
            if not (data_dir() / "qmt_full_body").is_dir():
                print(f"skipping qmt: {data_dir() / 'qmt_full_body'} not found (set BODYPAD_DATA)")
            else:
                result["qmt"] = run_qmt(Path(tmp))
                print_table(["qmt", "value"], [[k, v] for k, v in result["qmt"].items()])
    if args.json:
        emit_json(result)
    return 0


def run_bvh(clips: str | None, result: dict) -> None:
    folder = data_dir() / "cmu_bvh"
    if not folder.is_dir():
        print(f"skipping bvh: {folder} not found (set BODYPAD_DATA)")
        return
    names = clips.split(",") if clips else sorted(p.stem for p in folder.glob("*.bvh"))
    for name in names:
        result["bvh"][name] = run_clip(folder / f"{name}.bvh")
    print_table(["clip", "mean cm", "max cm", "root drift cm/m", "path m"],
                [[k, v["mean_cm"], v["max_cm"], v["root_drift_cm_per_m"], v["path_m"]]
                 for k, v in result["bvh"].items()])


def run_steps(tmp: Path, reference_python: str | None, result: dict) -> None:
    headers = ["dataset", "P", "R", "F1", "median ms", "p95 ms", "ref", "det", "side acc", "F1 ±250ms",
               "reference F1", "ref. F1 ±250ms", "ref. median ms"]
    rows = []
    if reference_python is None:
        print("reference libraries not run: gaitmap pins numpy < 2.1 (older than this environment's) and its Rampp "
              "and BarthDtw live in gaitmap_mad (AGPL-3.0), so they are kept out of this environment; install them "
              "and mobgap in a separate one and give --reference-python PATH (see bench/skeleton_reference.py)")
    if (data_dir() / "gaitmap").is_dir():
        ours, theirs = steps_gaitmap(tmp, reference_python)
        if theirs is not None:
            ours.update({f"reference_{k}": theirs[k] for k in ("f1", "median_ms", "f1_250ms")})
        result["steps"]["gaitmap"] = ours
    else:
        print(f"skipping steps/gaitmap: {data_dir() / 'gaitmap'} not found (set BODYPAD_DATA)")
    if (data_dir() / "mobgap").is_dir():
        ours, theirs, per_trial = steps_mobgap(tmp, reference_python)
        for key, value in ours.items():
            if key in theirs:
                value.update({f"reference_{k}": theirs[key][k] for k in ("f1", "median_ms", "f1_250ms")})
            result["steps"][key] = value
        for name, row, side in per_trial:
            rows.append([f"  {name}", row["precision"], row["recall"], row["f1"], row["median_ms"], row["p95_ms"],
                         row["n_reference"], row["n_detected"], side, "", row.get("reference_f1", "-"), "", ""])
    else:
        print(f"skipping steps/mobgap: {data_dir() / 'mobgap'} not found (set BODYPAD_DATA)")
    rows = [[k, v["precision"], v["recall"], v["f1"], v["median_ms"], v["p95_ms"], v["n_reference"], v["n_detected"],
             v.get("side_accuracy", "-"), v["f1_250ms"], v.get("reference_f1", "-"), v.get("reference_f1_250ms", "-"),
             v.get("reference_median_ms", "-")] for k, v in result["steps"].items()] + rows
    print(f"initial contacts, match tolerance ±{MATCH_TOLERANCE_S * 1000:.0f} ms "
          "(reference: gaitmap BarthDtw+Rampp, mobgap IcdIonescu, scored the same way)")
    print_table(headers, rows)


if __name__ == "__main__":
    raise SystemExit(main())
