"""Pipeline stages: thin adapters that run the pure `core` algorithms on the pipeline's values.

Each stage has a `name`, `process(value) -> value | None`, `close()` and `status()`; the pipeline
(`bodypad.pipeline`) is the only module that chains them. `pose_stages` builds the two every
posing run starts with, the same way for `run`, `calibrate` and the analysis commands; `build_stages`
the whole chain of a profile run.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from bodypad.errors import UsageError


def pose_stages(fusion: str | None = None, body: Any = None, calibration: Any = None, *,
                with_skeleton: bool = True, calibrate: bool | None = None, correction: Any = None) -> list[Any]:
    """Fusion, then (optionally) the skeleton: orientations per sensor -> a posed, walking body.

    `body`: a body configuration file path or a loaded `BodyConfig` (None: the paper's 10-sensor
    placement; its mounts go to the fusion stage). `calibration`: a file from `bodypad calibrate`
    or a loaded `Calibration`. `calibrate`: start the calibration routine at the first tick; by
    default exactly when no calibration is given, as a suit does when it is put on. `correction`:
    a model file from `bodypad train-correction` (or a loaded `CorrectionModel`) applied to every
    pose right after the skeleton (`bodypad.stages.correction.CorrectionStage`); it must have been
    trained for this body configuration.
    """
    from bodypad.core.fusion import DEFAULT_FILTER
    from bodypad.files.body_config import BodyConfig, load_body_config
    from bodypad.stages.fusion import FusionStage

    config = body if isinstance(body, BodyConfig) else load_body_config(body)
    stages: list[Any] = [FusionStage(fusion or DEFAULT_FILTER, mounts=config.mounts)]
    if with_skeleton:
        from bodypad.files.calibration import load_calibration
        from bodypad.stages.skeleton import SkeletonStage

        if isinstance(calibration, str | Path):
            calibration = load_calibration(calibration)
        skeleton = SkeletonStage(config, calibration)
        if skeleton.steps is not None:  # foot or trunk step detectors see every sample of a tick
            stages[0].earlier_for = frozenset(skeleton.steps.sensor_ids.values())
        if calibration is None if calibrate is None else calibrate:
            skeleton.calibrate()
        stages.append(skeleton)
        if correction is not None:
            from bodypad.learned.correction import CorrectionModel
            from bodypad.stages.correction import CorrectionStage

            stages.append(CorrectionStage(correction, config.skeleton()) if isinstance(correction, CorrectionModel)
                          else CorrectionStage.from_file(correction, config.skeleton()))
    return stages


def build_stages(source: Any, profile: str, output: str | None, *, fusion: str = "vqf",
                 truth_skeleton: bool = False, body: Path | None = None, calibration: Path | None = None,
                 correction: Path | None = None, on_report: Callable[[str], None] | None = None,
                 backend: Any = None, open_backend: Callable[[str], Any] | None = None,
                 stage_options: dict[str, Any] | None = None) -> list[Any]:
    """The stages of a profile run: fusion -> skeleton -> features -> rules -> output.

    `profile` is a shipped name (fps, flight, powerpoint) or a path. Events go to the output their
    rule names, the others to the default output: `output` (``--output``), else the profile's
    ``output``, else `bodypad.outputs.DEFAULT_BACKEND` (docs/outputs.md, "Several outputs"). A
    dry-run `output` (log, record) or a built `backend` takes every event instead. Backends are
    opened by `open_backend(name)` (default `create_backend`), all before the run starts.
    `stage_options` go to `OutputStage` (e.g. ``{"stall_release_s": None}``: no stall watchdog).
    With `truth_skeleton` (simulated sources only) the simulator's ground-truth pose replaces
    fusion and skeleton (`bodypad.stages.truth.TruthPoseStage`): a reference for benchmarks.
    `correction`: a learned correction model applied after the skeleton (`bodypad.stages.pose_stages`).
    """
    from bodypad.outputs import DEFAULT_BACKEND, OutputStage, backend_info, create_backend
    from bodypad.rules import RulesStage, load_profile, shipped_profile
    from bodypad.rules.engine import output_routes
    from bodypad.rules.shipped import SHIPPED
    from bodypad.stages.features import FeaturesStage, learned_gestures
    from bodypad.stages.truth import TruthPoseStage

    path = Path(profile)
    if not path.exists() and profile.removesuffix(".yaml") in SHIPPED:
        path = shipped_profile(profile)
    loaded = load_profile(path)  # validated before anything runs (errors name file and path)
    if truth_skeleton:
        simulation = getattr(source, "simulation", None)
        if simulation is None:
            raise UsageError("the ground-truth skeleton needs a simulated source (sim://NAME)")
        if correction is not None:
            raise UsageError("a correction applies to the skeleton stage's poses, not the ground truth: "
                             "drop the correction or the ground-truth skeleton")
        stages: list[Any] = [TruthPoseStage(simulation)]
    else:
        from bodypad.stages import pose_stages

        stages = pose_stages(fusion, body, calibration, correction=correction)
    rules = RulesStage(path, on_report=on_report)
    opener = create_backend if open_backend is None else open_backend
    if backend is None and output is not None and backend_info(output).dry_run:
        backend = opener(output)
    if backend is not None:
        out = OutputStage(backend, **(stage_options or {}))
    else:
        out = OutputStage(default=lambda: output or rules.engine.profile.output or DEFAULT_BACKEND,
                          open_backend=opener, **(stage_options or {}))
    try:
        out.prepare(output_routes(loaded))  # errors (no display, no uinput, a target missing) before the run
    except BaseException:
        out.close()
        raise
    stages += [FeaturesStage(gestures=learned_gestures(loaded)), rules, out]
    return stages
