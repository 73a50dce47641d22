"""`bodypad calibrate SOURCE_URL [-o FILE] [--body FILE]`: run the calibration and write its file.

The source is read through the fusion and skeleton stages; the skeleton stage's calibration
procedure (`bodypad.core.calibration.CalibrationProcedure`) prints its countdown and stillness
messages as they change; when it finishes the result is written as JSON
(`bodypad.calibration_file`), and any sensor that looks wrongly mounted is named.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from bodypad.errors import BodypadError

DEFAULT_OUTPUT = "calibration.json"
#: Longest the command waits for the user to finish (source seconds of wall time).
DEFAULT_TIMEOUT_S = 90.0


class CalibrationFailed(BodypadError):
    """The procedure did not finish (source ended, timeout) or a sensor never appeared."""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``calibrate`` on an argparse subparsers object; the handler is `cmd_calibrate`."""
    p = subparsers.add_parser("calibrate", help="stand in the N-pose, then move: learn how each sensor is mounted",
                              description=__doc__.splitlines()[0])
    p.add_argument("source", metavar="SOURCE_URL", help="sensor source, e.g. serial:///dev/ttyUSB0 or sim://calibration")
    p.add_argument("-o", "--output", default=DEFAULT_OUTPUT,
                   help=f"calibration file to write (default {DEFAULT_OUTPUT})")
    p.add_argument("--body", default=None, help="body configuration YAML (default: the paper's 10-sensor placement)")
    p.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S, help="give up after this many seconds")
    p.set_defaults(func=cmd_calibrate)
    return p


class _Watcher:
    """Last pipeline stage: prints the calibration message whenever it changes; stops when done."""

    name = "calibrate-watch"

    def __init__(self, stage: Any, out: Any) -> None:
        self.stage = stage
        self.out = out
        self.last = ""
        self.pipeline: Any = None

    def process(self, value: Any) -> Any:
        message = f"[{self.stage.calibration_state}] {self.stage.calibration_message}"
        if message != self.last:
            self.last = message
            print(message, file=self.out, flush=True)
        if self.stage.calibration_state in ("calibrated", "failed") and self.pipeline is not None:
            self.pipeline.stop("calibrated")
        return value

    def close(self) -> None:
        pass


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Run the calibration from `args.source`; write `args.output`. Returns the exit code (0 on success)."""
    from bodypad.body_config import load_body_config
    from bodypad.calibration_file import save_calibration
    from bodypad.pipeline import Pipeline
    from bodypad.stages import pose_stages
    from bodypad.transports import open_source

    out = sys.stdout
    body = load_body_config(args.body)
    source = open_source(args.source)
    fusion, skeleton = pose_stages(body=body, calibrate=True)
    watcher = _Watcher(skeleton, out)
    pipeline = Pipeline(source, [fusion, skeleton, watcher])
    watcher.pipeline = pipeline
    pipeline.run(duration_s=getattr(args, "timeout", DEFAULT_TIMEOUT_S))
    cal = skeleton.calibration
    if skeleton.calibration_state != "calibrated" or cal is None:
        raise CalibrationFailed(f"calibration did not finish ({skeleton.calibration_message}); stand still in the "
                                f"N-pose when asked, then do a T-pose and walk a few steps, or give a longer --timeout")
    missing = sorted(set(body.segment_by_sensor) - set(cal.sensors))
    path = save_calibration(cal, args.output)
    for warning in skeleton.status()["mount_warnings"]:
        print(f"warning: {warning}", file=out)
    if missing:
        print(f"warning: no data from sensor(s) {', '.join(map(str, missing))}: they stay uncalibrated", file=out)
    print(f"calibration written to {path} ({len(cal.sensors)} sensors)", file=out)
    return 0
