"""The output backend raising while running: everything else released, one line, non-zero exit, no traceback.

In the pipeline: a device that refuses one key (the record backend with that key failing the way a
vanished uinput device or X server fails) while another input is held. Through the command line:
``bodypad run ... --output log`` whose stdout reader has gone away, so the backend's first write fails.
tests/outputs/test_stage.py checks that an exception in any other stage releases everything.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from bodypad.outputs import OutputStage
from bodypad.outputs.errors import OutputDeviceError
from bodypad.outputs.record import RecordBackend
from bodypad.pipeline import Pipeline
from tests.support.faults import aligned_calibration, fault_run, write_files


class RefusingDevice(RecordBackend):
    """The record backend, except that pressing `refused` fails as a device that went away does."""

    def __init__(self, refused: str) -> None:
        super().__init__()
        self.refused = refused

    def _press(self, target: str) -> None:
        if target == self.refused:
            raise OutputDeviceError(f"the device refused {target}: it went away")
        super()._press(target)


def test_a_backend_raising_stops_the_run_and_everything_else_is_released(tmp_path):
    scenario, profile = write_files(tmp_path)
    source, stages, _ = fault_run(f"sim://{scenario}?speed=max&duration_s=3", profile)
    device = RefusingDevice("q")  # fire (mouse_left) is pressed first, then the left hand's q fails
    stages = [OutputStage(device) if s.name == "output" else s for s in stages]
    closed = []
    pipeline = Pipeline(source, stages)
    pipeline.add_shutdown_hook(lambda: closed.append("hook"))
    with pytest.raises(OutputDeviceError, match="refused q"):
        pipeline.run()
    assert device.calls == [("press", "mouse_left"), ("release", "mouse_left")]
    assert device.held.targets() == frozenset() and device.closed
    assert closed == ["hook"]


@pytest.mark.skipif(os.name != "posix", reason="needs a POSIX pipe")
def test_the_command_line_reports_a_failing_output_in_one_line_and_exits_non_zero(tmp_path):
    scenario, profile = write_files(tmp_path)
    calibration = aligned_calibration(tmp_path / "calibration.json")
    read_end, write_end = os.pipe()
    os.close(read_end)  # whoever read bodypad's stdout is gone before the first event
    try:
        out = subprocess.run(
            [sys.executable, "-m", "bodypad", "run", f"sim://{scenario}?speed=max&mount=aligned&duration_s=2",
             "--profile", str(profile), "--calibration", str(calibration), "--output", "log", "--quiet"],
            stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write_end)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert lines == [lines[0]] and "Traceback" not in out.stderr
    assert lines[0].startswith("bodypad run: error: the log output cannot write to its stream any more")
    assert "choose another --output" in lines[0]
