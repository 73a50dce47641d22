"""Pipeline stages: thin adapters that run the pure `core` algorithms (and `learned` models) on the
pipeline's values (`bodypad.pipeline.values`), and the one assembly of a run.

Each stage has a `name`, `process(value) -> value | None`, `close()` and `status()`; the pipeline
(`bodypad.pipeline`) is the only module that chains them. `build_run` assembles a `Run`, the stages
of one run by role; `pose_stages` and `build_stages` give the same stages as a list (posing only,
and a whole profile run), the same way for `run`, `calibrate`, the analysis commands and benchmarks.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bodypad.errors import UsageError

if TYPE_CHECKING:
    from bodypad.core.calibration import Calibration
    from bodypad.files.body_config import BodyConfig
    from bodypad.learned.correction import CorrectionModel
    from bodypad.outputs import OutputBackend, OutputStage
    from bodypad.pipeline.values import AnyStage, Stage
    from bodypad.rules import RulesStage
    from bodypad.stages.correction import CorrectionStage
    from bodypad.stages.features import FeaturesStage
    from bodypad.stages.fusion import FusionStage
    from bodypad.stages.skeleton import SkeletonStage
    from bodypad.stages.truth import TruthPoseStage


@dataclass
class Run:
    """The stages of one run by role, in chain order; a role the run does not have is None.

    fusion (`Tick` -> `Orientations`) -> skeleton (-> `Pose`) -> correction (`Pose` -> `Pose`), or the
    simulator's ground truth (`Tick` -> `Pose`) in place of fusion and skeleton; then features
    (-> `FeatureTick`) -> rules (-> events) -> output (events -> events).
    """

    fusion: FusionStage | None = None
    skeleton: SkeletonStage | None = None
    correction: CorrectionStage | None = None
    truth: TruthPoseStage | None = None
    features: FeaturesStage | None = None
    rules: RulesStage | None = None
    output: OutputStage | None = None

    def stages(self) -> list[AnyStage]:
        """The stages in chain order, for `bodypad.pipeline.Pipeline`."""
        chain: list[AnyStage | None] = [self.truth, self.fusion, self.skeleton, self.correction, self.features,
                                        self.rules, self.output]
        return [s for s in chain if s is not None]


def _typed_chain(run: Run) -> None:
    """Nothing at run time: mypy checks here that each role's stage takes what the one before it gives."""
    from bodypad.core.pose import Pose
    from bodypad.events import InputEvent
    from bodypad.pipeline.values import FeatureTick, Orientations, Tick

    fusion: Stage[Tick, Orientations] | None = run.fusion
    skeleton: Stage[Orientations, Pose] | None = run.skeleton
    correction: Stage[Pose, Pose] | None = run.correction
    truth: Stage[Tick, Pose] | None = run.truth
    features: Stage[Pose, FeatureTick] | None = run.features
    rules: Stage[FeatureTick, list[InputEvent]] | None = run.rules
    output: Stage[list[InputEvent], object] | None = run.output
    del fusion, skeleton, correction, truth, features, rules, output


def build_run(source: object = None, profile: str | None = None, output: str | None = None, *,
              fusion: str | None = None, body: str | Path | BodyConfig | None = None,
              calibration: str | Path | Calibration | None = None, with_skeleton: bool = True,
              calibrate: bool | None = None, correction: str | Path | CorrectionModel | None = None,
              truth_skeleton: bool = False, on_report: Callable[[str], None] | None = None,
              backend: OutputBackend | None = None, open_backend: Callable[[str], OutputBackend] | None = None,
              stage_options: dict[str, Any] | None = None) -> Run:
    """The stages of a run. Posing: fusion, then (`with_skeleton`) the skeleton, then (`correction`) the
    learned correction; with a `profile`, then features, rules and output.

    `body`: a body configuration file path or a loaded `BodyConfig` (None: the paper's 10-sensor
    placement; its mounts go to the fusion stage). `calibration`: a file from `bodypad calibrate` or a
    loaded `Calibration`. `calibrate`: start the calibration routine at the first tick; by default
    exactly when no calibration is given, as a suit does when it is put on. `correction`: a model file
    from `bodypad train-correction` (or a loaded `CorrectionModel`) applied to every pose right after
    the skeleton (`bodypad.stages.correction.CorrectionStage`); it must have been trained for this
    body configuration.

    `profile` is a shipped name (fps, flight, powerpoint) or a path. Events go to the output their rule
    names, the others to the default output: `output` (``--output``), else the profile's ``output``,
    else `bodypad.outputs.DEFAULT_BACKEND` (docs/outputs.md, "Several outputs"). A dry-run `output`
    (log, record) or a built `backend` takes every event instead. Backends are opened by
    `open_backend(name)` (default `create_backend`), all before the run starts. `stage_options` go to
    `OutputStage` (e.g. ``{"stall_release_s": None}``: no stall watchdog). With `truth_skeleton`
    (simulated sources only) the simulator's ground-truth pose replaces fusion and skeleton
    (`bodypad.stages.truth.TruthPoseStage`): a reference for benchmarks.
    """
    run = Run()
    loaded = None
    if profile is not None:
        from bodypad.rules import load_profile, shipped_profile
        from bodypad.rules.shipped import SHIPPED

        path = Path(profile)
        if not path.exists() and profile.removesuffix(".yaml") in SHIPPED:
            path = shipped_profile(profile)
        loaded = load_profile(path)  # validated before anything runs (errors name file and path)
    if truth_skeleton:
        from bodypad.stages.truth import TruthPoseStage

        simulation = getattr(source, "simulation", None)
        if simulation is None:
            raise UsageError("the ground-truth skeleton needs a simulated source (sim://NAME)")
        if correction is not None:
            raise UsageError("a correction applies to the skeleton stage's poses, not the ground truth: "
                             "drop the correction or the ground-truth skeleton")
        run.truth = TruthPoseStage(simulation)
    else:
        _pose(run, fusion, body, calibration, with_skeleton, calibrate, correction)
    if loaded is None:
        return run
    from bodypad.outputs import DEFAULT_BACKEND, OutputStage, backend_info, create_backend
    from bodypad.rules import RulesStage
    from bodypad.rules.engine import output_routes
    from bodypad.stages.features import FeaturesStage, learned_gestures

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
    run.features, run.rules, run.output = FeaturesStage(gestures=learned_gestures(loaded)), rules, out
    return run


def _pose(run: Run, fusion: str | None, body: str | Path | BodyConfig | None,
          calibration: str | Path | Calibration | None, with_skeleton: bool, calibrate: bool | None,
          correction: str | Path | CorrectionModel | None) -> None:
    """Fill the posing roles of `run` (see `build_run`)."""
    from bodypad.core.fusion import DEFAULT_FILTER
    from bodypad.files.body_config import BodyConfig, load_body_config
    from bodypad.stages.fusion import FusionStage

    config = body if isinstance(body, BodyConfig) else load_body_config(body)
    run.fusion = FusionStage(fusion or DEFAULT_FILTER, mounts=config.mounts)
    if not with_skeleton:
        return
    from bodypad.files.calibration import load_calibration
    from bodypad.stages.skeleton import SkeletonStage

    loaded = load_calibration(calibration) if isinstance(calibration, str | Path) else calibration
    skeleton = SkeletonStage(config, loaded)
    if skeleton.steps is not None:  # foot or trunk step detectors see every sample of a tick
        run.fusion.earlier_for = frozenset(skeleton.steps.sensor_ids.values())
    if loaded is None if calibrate is None else calibrate:
        skeleton.calibrate()
    run.skeleton = skeleton
    if correction is not None:
        from bodypad.learned.correction import CorrectionModel
        from bodypad.stages.correction import CorrectionStage

        run.correction = (CorrectionStage(correction, config.skeleton()) if isinstance(correction, CorrectionModel)
                          else CorrectionStage.from_file(correction, config.skeleton()))


def pose_stages(fusion: str | None = None, body: str | Path | BodyConfig | None = None,
                calibration: str | Path | Calibration | None = None, *, with_skeleton: bool = True,
                calibrate: bool | None = None, correction: str | Path | CorrectionModel | None = None,
                ) -> list[AnyStage]:
    """Fusion, then (optionally) the skeleton and the correction, as a list (see `build_run`)."""
    return build_run(fusion=fusion, body=body, calibration=calibration, with_skeleton=with_skeleton,
                     calibrate=calibrate, correction=correction).stages()


def build_stages(source: object, profile: str, output: str | None, *, fusion: str = "vqf",
                 truth_skeleton: bool = False, body: str | Path | None = None, calibration: str | Path | None = None,
                 correction: str | Path | None = None, on_report: Callable[[str], None] | None = None,
                 backend: OutputBackend | None = None, open_backend: Callable[[str], OutputBackend] | None = None,
                 stage_options: dict[str, Any] | None = None) -> list[AnyStage]:
    """The stages of a profile run as a list: fusion -> skeleton -> features -> rules -> output (see `build_run`)."""
    return build_run(source, profile, output, fusion=fusion, truth_skeleton=truth_skeleton, body=body,
                     calibration=calibration, correction=correction, on_report=on_report, backend=backend,
                     open_backend=open_backend, stage_options=stage_options).stages()
