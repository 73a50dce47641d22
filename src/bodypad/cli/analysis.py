"""The analysis subcommands: ``export``, ``plot``, ``compare``, ``train-correction``, ``learn-gesture``.

`add_parsers(subparsers)` adds them to the ``bodypad`` command line (`bodypad.cli.build_parser`);
each ``cmd_*`` takes the parsed arguments and returns an exit code. FILE is a pose CSV (written by
``bodypad export --csv``) or a recorded session, which is posed by the real pipeline (fusion and
skeleton stages) first. User mistakes raise `BodypadError` subclasses (one line, with the fix).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from bodypad.cli.progress import Steps
from bodypad.errors import UsageError


def _joint_list(text: str) -> list[str]:
    from bodypad.core.skeleton import JOINTS

    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in JOINTS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"unknown joint(s) {', '.join(bad) or '(none)'}; joints are: "
                                         f"{', '.join(JOINTS)}")
    return names


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, not {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a number above 0, not {text!r}")
    return value


def _gesture_name(text: str) -> str:
    """A gesture name a profile can declare (``gestures: {NAME: FILE}``, features ``gesture.NAME``)."""
    import re

    from bodypad.core.feature_catalog import GESTURE_DISTANCE_SUFFIX

    if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_\-]{0,63}", text) or text.endswith(GESTURE_DISTANCE_SUFFIX):
        raise argparse.ArgumentTypeError(f"bad gesture name {text!r}: use letters, digits, _ and - (at most 64, "
                                         f"no dots, not ending in {GESTURE_DISTANCE_SUFFIX}), e.g. wave")
    return text


def _windows(text: str) -> list[tuple[float, float]]:
    out = []
    for part in text.split(","):
        try:
            a, b = (float(v) for v in part.split("-", 1))
        except ValueError:
            raise argparse.ArgumentTypeError(f"bad window {part!r}: write START-END in seconds, e.g. 2.1-2.9") from None
        if not b > a:
            raise argparse.ArgumentTypeError(f"bad window {part!r}: the end must come after the start")
        out.append((a, b))
    return out


def _add_file(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", type=Path,
                   help="a pose CSV (bodypad export --csv) or a recorded session (.bpr), posed by the pipeline")
    p.add_argument("--fusion", metavar="FILTER", help="orientation filter when posing a session (default: vqf)")
    p.add_argument("--calibrate", action="store_true",
                   help="the session starts with the calibration routine: calibrate from it and keep only the "
                   "poses after calibration")


def add_parsers(sub: Any) -> None:
    """Add the analysis subcommands to `sub` (the object `ArgumentParser.add_subparsers` returns)."""
    ex = sub.add_parser("export", help="write a session's poses as BVH or CSV", description=(
        "Write the skeleton's motion as a BVH (y up, root translation, ZXY Euler channels; for Blender and "
        "other mocap tools) or as a CSV of joint positions (m) and segment orientations over time."))
    _add_file(ex)
    out = ex.add_mutually_exclusive_group(required=True)
    out.add_argument("--bvh", metavar="OUT", type=Path, help="BVH file to write")
    out.add_argument("--csv", metavar="OUT", type=Path, help="pose CSV file to write")
    ex.add_argument("--bvh-units", choices=("cm", "m", "mm"), default="cm", help="BVH length unit (default cm)")
    ex.add_argument("--rate-hz", type=_positive, help="BVH frame rate (default: the poses' median rate)")
    ex.add_argument("--height-m", type=_positive,
                    help="body height for the BVH's segment offsets (default: lengths fitted to the poses)")
    ex.set_defaults(func=cmd_export)

    pl = sub.add_parser("plot", help="plot joint coordinates over time, or raw sensor signals", description=(
        "Joint coordinates over time as in the paper's Fig. 10 (optionally over an aligned reference), "
        "or with --sensors each sensor's raw accelerometer and gyroscope signals from a session."))
    _add_file(pl)
    pl.add_argument("-o", "--output", metavar="FIG", type=Path, required=True, help="image to write (.png, .svg…)")
    pl.add_argument("--joints", type=_joint_list, default=["chest", "left_wrist", "right_ankle"],
                    help="comma-separated joints (default chest,left_wrist,right_ankle)")
    pl.add_argument("--reference", metavar="REF", type=Path, help="overlay this reference (joint CSV or BVH)")
    pl.add_argument("--sensors", action="store_true", help="plot the session's raw sensor signals instead")
    pl.set_defaults(func=cmd_plot)

    cp = sub.add_parser("compare", help="compare joint trajectories with a reference", description=(
        "Align a reference (camera joint CSV or mocap BVH) with bodypad's joints in time (cross-correlation) "
        "and space (least-squares rigid transform), then report per-joint RMSE, max error and jitter."))
    _add_file(cp)
    cp.add_argument("reference", metavar="REFERENCE", type=Path, help="joint CSV (t_s, chest_x_m, …) or BVH")
    _add_compare_options(cp)
    cp.add_argument("--json", action="store_true", help="print the result as one JSON object")
    cp.add_argument("--plot", metavar="FIG", type=Path, help="also plot the compared joints with the reference")
    cp.set_defaults(func=cmd_compare)

    tc = sub.add_parser("train-correction", help="train the learned correction against a reference",
                        description="Train the paper's back-propagation network (Algorithm 1) on paired frames, "
                        "bodypad's joints as input and the aligned reference's as target; save it as .npz.")
    _add_file(tc)
    tc.add_argument("reference", metavar="REFERENCE", type=Path, help="joint CSV or BVH recorded at the same time")
    tc.add_argument("-o", "--output", metavar="MODEL", type=Path, required=True, help="model file to write (.npz)")
    _add_compare_options(tc)
    tc.add_argument("--hidden", type=int, default=64, help="hidden units (default 64)")
    tc.add_argument("--epochs", type=int, default=600, help="most epochs (default 600; early stopping)")
    tc.add_argument("--patience", type=int, default=40, help="epochs without validation gain before stopping")
    tc.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    tc.add_argument("--height-m", type=_positive, help="body height stored with the model (default: fitted)")
    tc.set_defaults(func=cmd_train_correction)

    lg = sub.add_parser("learn-gesture", help="learn a custom gesture from marked examples", description=(
        "Add examples of gesture NAME, the given time windows of FILE, to a gesture model (DTW nearest "
        "neighbour with a rejection threshold); five examples are a good start."))
    lg.add_argument("name", metavar="NAME", type=_gesture_name,
                    help="the gesture's name (a profile reads it as gesture.NAME)")
    _add_file(lg)
    lg.add_argument("--windows", type=_windows, required=True, metavar="T0-T1,…",
                    help="example windows in seconds of FILE's time, e.g. 2.1-2.9,5.0-5.8")
    lg.add_argument("-o", "--output", metavar="MODEL", type=Path, required=True,
                    help="gesture model (.npz); examples are added when it exists")
    lg.set_defaults(func=cmd_learn_gesture)


def _add_compare_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--joints", type=_joint_list, help="joints to compare (default: all the reference has)")
    p.add_argument("--max-lag-s", type=_positive, default=2.0, help="largest time offset searched (default 2 s)")
    p.add_argument("--lag-s", type=float, help="use this time offset (s, added to reference times) instead")
    p.add_argument("--scale", action="store_true", help="also estimate a scale (reference in unknown units)")
    p.add_argument("--bvh-unit-m", type=_positive, default=0.01,
                   help="metres per unit of a BVH reference (default 0.01: centimetres)")


def _track(args: argparse.Namespace, steps: Steps | None = None) -> Any:
    from bodypad.analysis.track import is_pose_csv, load_track

    if not args.file.is_file():
        raise UsageError(f"{args.file}: no such file (give a pose CSV or a session .bpr)")
    options: dict[str, Any] = {"filter_name": args.fusion} if getattr(args, "fusion", None) else {}
    if getattr(args, "calibrate", False):
        options.update(calibrate=True, calibrated_only=True)
    label = f"reading {args.file.name}" if is_pose_csv(args.file) else f"posing {args.file.name} (fusion, skeleton)"
    with (steps or Steps(1, enabled=False)).step(label) as step:
        if steps is not None and steps.enabled and not is_pose_csv(args.file):
            options["on_progress"] = step.update  # a bar instead of the spinner
        return load_track(args.file, **options)


def _compare(args: argparse.Namespace, track: Any, steps: Steps | None = None) -> Any:
    from bodypad.analysis.compare import compare, load_reference

    with (steps or Steps(1, enabled=False)).step(f"aligning with {args.reference.name}"):
        reference = load_reference(args.reference, bvh_unit_m=args.bvh_unit_m)
        return compare(track, reference, joints=args.joints, max_lag_s=args.max_lag_s, lag_s=args.lag_s,
                       scale=args.scale)


def cmd_export(args: argparse.Namespace) -> int:
    from bodypad.analysis.export import fitted_skeleton, fk_mismatch_m, write_bvh
    from bodypad.analysis.track import write_csv
    from bodypad.core.skeleton import Skeleton

    steps = Steps(2)  # on a terminal: which step runs, and for how long
    track = _track(args, steps)
    if args.csv is not None:
        with steps.step(f"writing {args.csv.name}"):
            write_csv(track, args.csv)
        print(f"wrote {args.csv}: {len(track)} poses over {track.t_s[-1] - track.t_s[0]:.2f} s")
        return 0
    skeleton = Skeleton.from_height(args.height_m) if args.height_m else fitted_skeleton(track)
    mismatch = fk_mismatch_m(track, skeleton)
    if mismatch > 0.001:
        print(f"note: the poses' joints differ from forward kinematics of their orientations by up to "
              f"{mismatch * 1000:.0f} mm on this body; the BVH follows the orientations", file=sys.stderr)
    with steps.step(f"writing {args.bvh.name}"):
        write_bvh(track, args.bvh, skeleton, units=args.bvh_units, rate_hz=args.rate_hz)
    print(f"wrote {args.bvh}: {len(track.uniform(args.rate_hz))} frames, units {args.bvh_units}, y up")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from bodypad.analysis import plots

    if args.sensors:
        if args.reference is not None:
            raise UsageError("--sensors plots raw signals; drop --reference (it applies to joint plots)")
        plots.plot_sensors(args.file, args.output)
    else:
        track = _track(args)
        comparison = None
        if args.reference is not None:
            from bodypad.analysis.compare import compare, load_reference

            comparison = compare(track, load_reference(args.reference))
        plots.plot_joints(track, args.output, args.joints, comparison=comparison)
    print(f"wrote {args.output}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    steps = Steps(3 if args.plot is not None else 2)
    track = _track(args, steps)
    result = _compare(args, track, steps)
    if args.plot is not None:
        from bodypad.analysis.plots import plot_joints

        with steps.step(f"plotting {args.plot.name}"):
            plot_joints(track, args.plot, list(result.rmse_m), comparison=result)
    if args.json:
        print(json.dumps(result.as_dict()))
    else:
        print(result.table())
    return 0


def cmd_train_correction(args: argparse.Namespace) -> int:
    import numpy as np

    from bodypad.analysis.export import fitted_skeleton
    from bodypad.core.skeleton import Skeleton
    from bodypad.learned.correction import train_correction

    steps = Steps(3)
    track = _track(args, steps)
    result = _compare(args, track, steps)
    inputs = track.resample(result.t_s).joint_m
    targets = result.reference_aligned_m
    with steps.step(f"training the correction (at most {args.epochs} epochs, early stopping)") as step:
        model, report = train_correction(inputs, targets, hidden=args.hidden, epochs=args.epochs,
                                         patience=args.patience, seed=args.seed,
                                         on_epoch=lambda done: step.update(done / args.epochs),
                                         skeleton=Skeleton.from_height(args.height_m) if args.height_m
                                         else fitted_skeleton(track))
    model.meta["alignment"] = {"lag_s": result.lag_s, "scale": result.scale,
                               "rotation": np.asarray(result.rotation).tolist(),
                               "translation_m": np.asarray(result.translation_m).tolist()}
    model.save(args.output)
    print(f"wrote {args.output}: validation RMSE {report.val_rmse_before_m * 1000:.1f} mm -> "
          f"{report.val_rmse_after_m * 1000:.1f} mm ({report.factor:.2f}x) over {report.val_frames} frames, "
          f"{report.epochs} epochs (best {report.best_epoch})"
          + (", no gain: saved as the identity" if report.identity_fallback else ""))
    return 0


def cmd_learn_gesture(args: argparse.Namespace) -> int:
    from bodypad.learned.gestures import GestureModel, add_examples

    track = _track(args)
    model = GestureModel.load(args.output) if args.output.is_file() else GestureModel()
    add_examples(model, args.name, track, args.windows, str(args.file))
    model.fit()
    model.save(args.output)
    print(f"wrote {args.output}: {args.name} from {len(model.examples[args.name])} examples, threshold "
          f"{model.thresholds[args.name]:.3f}; gestures: {', '.join(model.examples)}")
    return 0
