"""Pipeline stages: thin adapters that run the pure `core` algorithms on the pipeline's values.

Each stage has a `name`, `process(value) -> value | None`, `close()` and `status()`; the pipeline
(`bodypad.pipeline`) is the only module that chains them. `pose_stages` builds the two every
posing run starts with, the same way for `run`, `calibrate` and the analysis commands.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def pose_stages(fusion: str | None = None, body: Any = None, calibration: Any = None, *,
                with_skeleton: bool = True, calibrate: bool | None = None, correction: Any = None) -> list[Any]:
    """Fusion, then (optionally) the skeleton: orientations per sensor -> a posed, walking body.

    `body`: a body configuration file path or a loaded `BodyConfig` (None: the paper's 10-sensor
    placement; its mounts go to the fusion stage). `calibration`: a file from `bodypad calibrate`
    or a loaded `Calibration`. `calibrate`: start the calibration routine at the first tick; by
    default exactly when no calibration is given, as a suit does when it is put on. `correction`:
    a model file from `bodypad train-correction` (or a loaded `CorrectionModel`) applied to every
    pose right after the skeleton (`bodypad.analysis.correction.CorrectionStage`); it must have been
    trained for this body configuration.
    """
    from bodypad.body_config import BodyConfig, load_body_config
    from bodypad.core.fusion import DEFAULT_FILTER
    from bodypad.stages.fusion import FusionStage

    config = body if isinstance(body, BodyConfig) else load_body_config(body)
    stages: list[Any] = [FusionStage(fusion or DEFAULT_FILTER, mounts=config.mounts)]
    if with_skeleton:
        from bodypad.calibration_file import load_calibration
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
            from bodypad.analysis.correction import CorrectionModel, CorrectionStage

            stages.append(CorrectionStage(correction, config.skeleton()) if isinstance(correction, CorrectionModel)
                          else CorrectionStage.from_file(correction, config.skeleton()))
    return stages
