#!/usr/bin/env python3
"""Orientation accuracy and throughput of every fusion filter on BROAD (real IMU + optical truth).

BROAD: D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD — A Benchmark for Robust Inertial Orientation
Estimation", Data 6(7), 2021, doi:10.3390/data6070072 (CC BY 4.0). Data are found in ``--data``, else
``$BODYPAD_DATA/broad``, else ``../shared/datasets/broad`` beside the checkout: any folder of BROAD-style
HDF5 trials (``imu_acc`` m/s², ``imu_gyr`` rad/s, ``imu_mag`` µT, ``opt_quat`` (w, x, y, z) ENU,
``movement``, attribute ``sampling_rate``) with ``trials.json`` naming the groups of each trial.

Errors follow BROAD's definitions (its ``broad_utils.py``): the earth-frame error ``e = q_imu ⊗ q_opt*``;
total ``2·acos|e_w|``, heading ``2·atan|e_z/e_w|``, inclination ``2·acos √(e_w² + e_z²)``; RMSE in degrees
over the ``movement`` samples (NaN truth ignored), then averaged over the trials of each group. 6D runs
(no magnetometer) first remove the constant heading offset (circular mean of the heading error over the
movement samples), which an IMU without magnetometer cannot know; the inclination error is invariant
to it, so it is removed for the record. 9D runs use the magnetometer.

Filters: bodypad's registered filters run through the per-sensor front-end
(`bodypad.core.fusion.SensorFusion`: screening, start-up bias, filter), one ``update`` call per sample as
the pipeline does; the ``vqf`` and ``imufusion`` packages run as references in the same run, also one
call per sample; the offline (non-causal) VQF runs on whole trials. ``samples_per_s`` is the per-sample
streaming rate (6D and 9D runs together); for the offline VQF it is its batch rate.

Output: a table; with ``--json`` one JSON object as the last line:
``{"trials": [...], "filters": {NAME: {"role", "incl_6d_deg", "total_9d_deg", "heading_9d_deg",
"samples_per_s"}}}`` with ``{"undisturbed", "disturbed", "all"}`` averages (null where not applicable).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bodypad.core import quat as Q
from bodypad.core.fusion import SensorFusion, SensorSpec, filter_class, filter_names, offline_quat

GROUPS = ("undisturbed", "disturbed", "all")
#: World NWU -> ENU: a +90° turn about z (BROAD's example code, process_data.py).
NWU_TO_ENU = np.array([math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)])


@dataclass
class Trial:
    name: str
    groups: set[str]
    rate_hz: float
    acc: np.ndarray
    gyr: np.ndarray
    mag: np.ndarray
    opt_quat: np.ndarray
    movement: np.ndarray


def default_data_dir() -> Path:
    env = os.environ.get("BODYPAD_DATA")
    if env:
        return Path(env) / "broad"
    return Path(__file__).resolve().parent.parent.parent / "shared" / "datasets" / "broad"


def _groups_from_name(name: str) -> set[str]:
    return {"disturbed"} if "_disturbed_" in f"_{name}_" and "undisturbed" not in name else {"undisturbed"}


def load_trials(folder: Path, limit: int | None = None) -> list[Trial]:
    import h5py

    info: dict[str, dict] = {}
    tj = folder / "trials.json"
    if tj.exists():
        with open(tj) as f:
            info = json.load(f).get("trials", {})
    trials = []
    for path in sorted(folder.glob("*.hdf5")) + sorted(folder.glob("*.h5")):
        name = path.stem
        groups = set(info[name]["groups"]) if name in info else _groups_from_name(name)
        with h5py.File(path, "r") as h:
            if "sampling_rate" in h.attrs:
                rate = float(np.asarray(h.attrs["sampling_rate"]).squeeze())
            else:
                rate = float(np.asarray(h["sampling_rate"][()]).squeeze())
            trials.append(Trial(
                name=name,
                groups=groups,
                rate_hz=rate,
                acc=np.ascontiguousarray(h["imu_acc"][()], dtype=np.float64),
                gyr=np.ascontiguousarray(h["imu_gyr"][()], dtype=np.float64),
                mag=np.ascontiguousarray(h["imu_mag"][()], dtype=np.float64),
                opt_quat=np.asarray(h["opt_quat"][()], dtype=np.float64),
                movement=np.asarray(h["movement"][()]).astype(bool).reshape(-1),
            ))
        if limit is not None and len(trials) >= limit:
            break
    return trials


# -- errors (BROAD's definitions) --------------------------------------------------------------------------
def errors_deg(q_est: np.ndarray, q_opt: np.ndarray, movement: np.ndarray, remove_heading: bool) -> dict:
    """RMSE (deg) of total, heading and inclination error over the movement samples."""
    e = Q.normalize(Q.multiply(Q.normalize(q_est), Q.conjugate(Q.normalize(q_opt))))
    if remove_heading:
        sel = movement & np.all(np.isfinite(e), axis=1)
        h = 2.0 * np.arctan2(e[sel, 3], e[sel, 0])
        offset = math.atan2(float(np.mean(np.sin(h))), float(np.mean(np.cos(h)))) if h.size else 0.0
        e = Q.multiply(Q.from_axis_angle([0.0, 0.0, 1.0], -offset), e)
    total = 2.0 * np.arccos(np.clip(np.abs(e[:, 0]), 0.0, 1.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        heading = 2.0 * np.arctan(np.abs(e[:, 3] / e[:, 0]))
    incl = 2.0 * np.arccos(np.clip(np.sqrt(e[:, 0] ** 2 + e[:, 3] ** 2), 0.0, 1.0))

    def rmse(x: np.ndarray) -> float:
        sel = x[movement]
        sel = sel[np.isfinite(sel)]
        return float(np.degrees(np.sqrt(np.mean(sel**2)))) if sel.size else math.nan

    return {"total": rmse(total), "heading": rmse(heading), "incl": rmse(incl)}


# -- runners: (trial, use_mag) -> (quat (N, 4), seconds) ---------------------------------------------------
Runner = Callable[[Trial, bool], tuple[np.ndarray, float]]


def bodypad_runner(name: str) -> Runner:
    def run(trial: Trial, use_mag: bool) -> tuple[np.ndarray, float]:
        sf = SensorFusion(SensorSpec(rate_hz=trial.rate_hz, has_mag=use_mag), name)
        n = trial.acc.shape[0]
        t = (np.arange(n) / trial.rate_hz).tolist()
        acc = trial.acc.tolist()
        gyr = trial.gyr.tolist()
        mag = trial.mag.tolist()
        out = np.empty((n, 4))
        upd = sf.update
        t0 = time.perf_counter()
        if use_mag:
            for i in range(n):
                upd(t[i], acc[i], gyr[i], mag[i])
                out[i] = sf.quat
        else:
            for i in range(n):
                upd(t[i], acc[i], gyr[i])
                out[i] = sf.quat
        return out, time.perf_counter() - t0

    return run


def vqf_reference(trial: Trial, use_mag: bool) -> tuple[np.ndarray, float]:
    import vqf

    v = vqf.VQF(1.0 / trial.rate_hz)
    n = trial.acc.shape[0]
    out = np.empty((n, 4))
    acc, gyr, mag = trial.acc, trial.gyr, trial.mag
    t0 = time.perf_counter()
    if use_mag:
        for i in range(n):
            v.update(gyr[i], acc[i], mag[i])
            out[i] = v.getQuat9D()
    else:
        for i in range(n):
            v.update(gyr[i], acc[i])
            out[i] = v.getQuat6D()
    return out, time.perf_counter() - t0


def imufusion_reference(trial: Trial, use_mag: bool) -> tuple[np.ndarray, float]:
    """x-io Fusion (Madgwick's revised AHRS) with its recommended settings and gyro offset correction.

    Run in its NWU convention and turned to ENU by a 90° heading rotation, as BROAD's own example code does
    for Madgwick's filter (imufusion 1.3's ENU setting came out 90° off in heading on BROAD).
    """
    import imufusion

    rate = trial.rate_hz
    ahrs = imufusion.Ahrs()
    ahrs.set_settings(imufusion.AhrsSettings(
        sample_rate=rate, convention=imufusion.CONVENTION_NWU, gain=0.5, gyroscope_range=2000.0,
        acceleration_rejection=10.0, magnetic_rejection=10.0, rejection_timeout=int(5 * rate),
    ))
    ahrs.set_sample_period(1.0 / rate)
    bias = imufusion.Bias()
    bias.set_settings(imufusion.BiasSettings(sample_rate=rate))
    n = trial.acc.shape[0]
    out = np.empty((n, 4))
    gyr_dps = np.degrees(trial.gyr)
    acc_g = trial.acc / 9.80665
    mag = trial.mag
    t0 = time.perf_counter()
    for i in range(n):
        g = bias.update(gyr_dps[i])
        if use_mag:
            ahrs.update(g, acc_g[i], mag[i])
        else:
            ahrs.update_no_magnetometer(g, acc_g[i])
        out[i] = ahrs.get_quaternion()
    seconds = time.perf_counter() - t0
    return Q.multiply(NWU_TO_ENU, out), seconds


def vqf_offline_runner(trial: Trial, use_mag: bool) -> tuple[np.ndarray, float]:
    t0 = time.perf_counter()
    q = offline_quat(trial.acc, trial.gyr, trial.mag if use_mag else None, trial.rate_hz)
    return q, time.perf_counter() - t0


@dataclass
class Entry:
    name: str
    role: str
    runner: Runner
    has_9d: bool
    note: str = ""


def entries(selected: list[str] | None) -> list[Entry]:
    out: list[Entry] = []
    for name in filter_names():
        cls = filter_class(name)
        role = "default" if name == filter_names()[0] else ("paper" if name.startswith("paper") else "other")
        out.append(Entry(name, role, bodypad_runner(name), cls.supports_mag))
    out.append(Entry("vqf-offline", "other", vqf_offline_runner, True, "non-causal, batch rate"))
    out.append(Entry("ref-vqf", "reference", vqf_reference, True, "vqf package"))
    out.append(Entry("ref-imufusion", "reference", imufusion_reference, True, "imufusion package"))
    if selected:
        out = [e for e in out if e.name in selected]
    return out


def group_means(per_trial: dict[str, float], trials: list[Trial]) -> dict[str, float | None]:
    res: dict[str, float | None] = {}
    for g in GROUPS:
        vals = [per_trial[t.name] for t in trials if (g == "all" or g in t.groups) and t.name in per_trial]
        vals = [v for v in vals if math.isfinite(v)]  # a trial without valid truth in motion has no error
        res[g] = round(float(np.mean(vals)), 4) if vals else None
    return res


def evaluate(entry: Entry, trials: list[Trial], log: Callable[[str], None]) -> dict:
    incl6: dict[str, float] = {}
    tot9: dict[str, float] = {}
    head9: dict[str, float] = {}
    samples = 0
    seconds = 0.0
    for trial in trials:
        q, sec = entry.runner(trial, False)
        samples += q.shape[0]
        seconds += sec
        incl6[trial.name] = errors_deg(q, trial.opt_quat, trial.movement, remove_heading=True)["incl"]
        if entry.has_9d:
            q, sec = entry.runner(trial, True)
            samples += q.shape[0]
            seconds += sec
            err = errors_deg(q, trial.opt_quat, trial.movement, remove_heading=False)
            tot9[trial.name] = err["total"]
            head9[trial.name] = err["heading"]
        log(f"  {entry.name:14s} {trial.name:45s} incl6 {incl6[trial.name]:6.2f}"
            + (f"  total9 {tot9[trial.name]:6.2f}  head9 {head9[trial.name]:6.2f}" if entry.has_9d else ""))
    return {
        "role": entry.role,
        "incl_6d_deg": group_means(incl6, trials),
        "total_9d_deg": group_means(tot9, trials) if entry.has_9d else None,
        "heading_9d_deg": group_means(head9, trials) if entry.has_9d else None,
        "samples_per_s": round(samples / seconds) if seconds > 0 else None,
    }


def table(results: dict[str, dict], notes: dict[str, str]) -> str:
    def cell(d: dict | None, g: str) -> str:
        if d is None or d.get(g) is None:
            return "     -"
        return f"{d[g]:6.2f}"

    head = (f"{'filter':14s} {'role':9s} | {'incl 6D [deg]':^22s} | {'total 9D [deg]':^22s} | "
            f"{'heading 9D [deg]':^22s} | {'samples/s':>10s}")
    sub = (f"{'':14s} {'':9s} | {'undis':>6s} {'dist':>6s} {'all':>6s}   | {'undis':>6s} {'dist':>6s} {'all':>6s}   "
           f"| {'undis':>6s} {'dist':>6s} {'all':>6s}   | {'':>10s}")
    lines = [head, sub, "-" * len(head)]
    for name, r in results.items():
        cols = []
        for key in ("incl_6d_deg", "total_9d_deg", "heading_9d_deg"):
            cols.append(" ".join(cell(r[key], g) for g in GROUPS) + "  ")
        sps = f"{r['samples_per_s']:>10,d}" if r["samples_per_s"] else f"{'-':>10s}"
        note = f"  ({notes[name]})" if notes.get(name) else ""
        lines.append(f"{name:14s} {r['role']:9s} | " + " | ".join(cols) + f" | {sps}{note}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=None, help="folder of BROAD-style trials (default: "
                    "$BODYPAD_DATA/broad, else ../shared/datasets/broad)")
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    ap.add_argument("--filters", nargs="*", default=None, help="only these filter names")
    ap.add_argument("--limit", type=int, default=None, help="only the first N trials (quick look)")
    ap.add_argument("--quiet", action="store_true", help="no per-trial lines")
    args = ap.parse_args(argv)

    def skip(reason: str) -> int:
        print(f"fusion_broad: skipped: {reason}")
        if args.json:
            print(json.dumps({"trials": [], "filters": {}, "skipped": reason}))
        return 0

    folder = args.data or default_data_dir()
    if not folder.is_dir() or not (any(folder.glob("*.hdf5")) or any(folder.glob("*.h5"))):
        return skip(f"no BROAD trials in {folder} (set BODYPAD_DATA or pass --data)")
    try:
        import h5py  # noqa: F401
    except ImportError:
        return skip("h5py is not installed (pip install 'bodypad[bench]')")
    trials = load_trials(folder, args.limit)
    n_samples = sum(t.acc.shape[0] for t in trials)
    print(f"BROAD: {len(trials)} trials, {n_samples} samples from {folder}")

    def log(msg: str) -> None:
        if not args.quiet:
            print(msg, flush=True)

    results: dict[str, dict] = {}
    notes: dict[str, str] = {}
    for entry in entries(args.filters):
        try:
            results[entry.name] = evaluate(entry, trials, log)
            notes[entry.name] = entry.note
        except ImportError as exc:
            print(f"  {entry.name}: skipped ({exc}); pip install 'bodypad[bench]'")
    print()
    print(table(results, notes))
    print("RMSE over movement phases, averaged per group; 6D with the heading offset removed.")
    if args.json:
        print(json.dumps({"trials": [t.name for t in trials], "filters": results}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
