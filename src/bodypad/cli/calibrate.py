"""`bodypad calibrate SOURCE_URL [-o FILE] [--body FILE]`: run the calibration and write its file.

The source is read through the fusion and skeleton stages; the skeleton stage's calibration
procedure (`bodypad.core.calibration.CalibrationProcedure`) prints its countdown and stillness
messages as they change; when it finishes the result is written as JSON
(`bodypad.files.calibration`), and any sensor that looks wrongly mounted is named.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from typing import Any

from bodypad.cli.doctor import SensorChecks
from bodypad.cli.terminal_keys import is_terminal, terminal_size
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


#: What each state of the procedure asks of the person, shown before its message.
STEP_LABELS = {"countdown": "step 1/3, get ready", "hold_still": "step 2/3, N-pose", "move": "step 3/3, move",
               "calibrated": "done", "failed": "failed", "uncalibrated": "waiting"}


class _Watcher:
    """Last pipeline stage: shows the procedure's step and message as they change; stops when done.

    On a terminal (`live`) each step's first message (its instruction) stays as a line, and the step's
    later messages (countdown, stillness) rewrite one line below it in place (CSI F and CSI J, so a
    message wrapped onto several rows is rewritten whole). Otherwise a line is printed when the step
    or the kind of message changes, and about once a second (source time) while only its numbers
    change.
    """

    name = "calibrate-watch"

    def __init__(self, stage: Any, out: Any, live: bool = False) -> None:
        self.stage = stage
        self.out = out
        self.live = live
        self.last = ""
        self._last_state = ""
        self._last_shape = ""
        self._last_print_s = -float("inf")
        self._open_line = False
        self._open_rows = 1
        self.pipeline: Any = None

    def say(self, text: str) -> None:
        """A line of its own (a warning), without breaking the line being rewritten."""
        if self._open_line:
            self.out.write("\n")
            self._open_line = False
        print(text, file=self.out, flush=True)

    def process(self, value: Any) -> Any:
        state = self.stage.calibration_state
        message = f"[{STEP_LABELS.get(state, state)}] {self.stage.calibration_message}"
        if message != self.last:
            self._show(state, message, getattr(value, "t_s", None))
            self.last = message
        if state in ("calibrated", "failed") and self.pipeline is not None:
            self.pipeline.stop("calibrated")
        return value

    def _show(self, state: str, message: str, t_s: float | None) -> None:
        if self.live:
            if state != self._last_state or state in ("calibrated", "failed"):
                # a new step: its instruction stays on the screen as a line of its own
                if self._open_line:
                    self.out.write("\n")
                self.out.write(message + "\n")
                self._open_line = False
            else:
                # back to the start of the line being rewritten, however many rows it wrapped onto; clear
                up = f"\x1b[{self._open_rows - 1}F" if self._open_line and self._open_rows > 1 else "\r"
                line = "    " + self.stage.calibration_message
                self.out.write(up + "\x1b[J" + line)
                self._open_rows = max(1, -(-len(line) // terminal_size(self.out)[0]))
                self._open_line = True
            self.out.flush()
        else:
            now = time.monotonic() if t_s is None else t_s  # source time: a replay prints what a person saw
            shape = re.sub(r"\d+\.\d+", "#", message)  # tenths of a second tick: about one line a second
            if shape != self._last_shape or state != self._last_state or now - self._last_print_s >= 0.95:
                print(message, file=self.out, flush=True)
                self._last_print_s = now
            self._last_shape = shape
        self._last_state = state

    def close(self) -> None:
        if self._open_line:
            self.out.write("\n")
            self.out.flush()
            self._open_line = False


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Run the calibration from `args.source`; write `args.output`. Returns the exit code (0 on success)."""
    from bodypad.files.body_config import load_body_config
    from bodypad.files.calibration import save_calibration
    from bodypad.pipeline import Pipeline
    from bodypad.stages import pose_stages
    from bodypad.transports import open_source

    out = sys.stdout
    body = load_body_config(args.body)
    source = open_source(args.source)
    fusion, skeleton = pose_stages(body=body, calibrate=True)
    live = is_terminal(out)
    watcher = _Watcher(skeleton, out, live=live)
    checks = SensorChecks(body.segment_by_sensor)  # a sensor that never sent HELLO, or never sent anything
    said: set[str] = set()

    def on_status(status: dict[str, Any]) -> None:
        for problem in checks.update(status):
            if problem not in said:
                said.add(problem)
                watcher.say(f"warning: {problem}")

    pipeline = Pipeline(source, [fusion, skeleton, watcher], on_status=on_status)
    watcher.pipeline = pipeline
    timeout_s = getattr(args, "timeout", DEFAULT_TIMEOUT_S)
    print(f"calibrating from {args.source}: stand where you will play and follow the steps "
          f"(up to {timeout_s:g} s; Ctrl-C stops)", file=out, flush=True)
    pipeline.run(duration_s=timeout_s)
    cal = skeleton.calibration
    if skeleton.calibration_state != "calibrated" and skeleton.calibration_message.startswith("waiting for sensor"):
        names = body.segment_by_sensor
        ids = [int(i) for i in re.findall(r"\d+", skeleton.calibration_message)]
        absent = ", ".join(f"{names.get(i, i)} (id {i})" for i in ids)
        raise CalibrationFailed(f"calibration did not start: no data from {absent}; power on and pair those "
                                "sensors, or give a --body file listing only the sensors you wear")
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
