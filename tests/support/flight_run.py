"""The flight profile on a short simulator scenario, through the real pipeline, into any backends.

Shared by the routing tests (record backends on this machine) and the uinput tests (the real
gamepad and keyboard in the VM): the same run, so the record run is the expected sequence of the
device run. It is the shipped ``profiles/flight.yaml`` with one rule added that sends a key to its
own output (``gear``: left hand up taps G on the ``uinput`` keyboard) and is run with the default
output ``gamepad`` (what ``--output gamepad`` does): axes and the A button go to the pad, G to the
keyboard. The pose is the simulator's ground truth (`build_stages(truth_skeleton=True)`), at a low
sample rate and as fast as possible (one tick per sample, so every run makes the same events):
under the VM's emulated CPU the whole run takes a few seconds of host time times ~25.

    python -m tests.support.flight_run FILE     # write the record run's calls as JSON to FILE
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "tests" / "outputs" / "data" / "flight-short.yaml"
SOURCE_URL = f"sim://{SCENARIO}?rate_hz=10&speed=max&duration_s=3.6"
#: The output rules without their own go to, as with ``--output gamepad``.
DEFAULT_OUTPUT = "gamepad"
GEAR_RULE = """
  - name: gear
    description: Left hand up also taps G on the keyboard (its own output).
    output: uinput
    when: {feature: left_hand.height_above_head_m, above: 0.15, hysteresis: 0.1}
    for_s: 0.05
    mode: tap
    do: {key: g}
"""


def write_profile(directory: Path) -> Path:
    """The flight profile plus the `gear` rule, written to `directory`/flight-routed.yaml."""
    text = (ROOT / "profiles" / "flight.yaml").read_text()
    path = directory / "flight-routed.yaml"
    path.write_text(text.rstrip("\n") + "\n" + GEAR_RULE)
    return path


def run(profile: Path, open_backend: Callable[[str], Any], output: str | None = DEFAULT_OUTPUT) -> str:
    """Play the scenario through `profile`; backends come from `open_backend(name)`. The end reason."""
    from bodypad.pipeline import Pipeline
    from bodypad.stages import build_stages
    from bodypad.transports import open_source

    source = open_source(SOURCE_URL)
    # No stall watchdog: a tick slower than its 0.25 s (a loaded machine, the emulated VM) would release and
    # restore what is held, and the record run and the device run would differ by that.
    stages = build_stages(source, str(profile), output, truth_skeleton=True, open_backend=open_backend,
                          stage_options={"stall_release_s": None})
    return Pipeline(source, stages).run().reason


def record_run(directory: Path, output: str | None = DEFAULT_OUTPUT) -> dict[str, list[list[Any]]]:
    """The run into record backends (one per output name, with that output's target names): name -> calls."""
    from bodypad.outputs import target_set
    from bodypad.outputs.record import RecordBackend

    opened: dict[str, RecordBackend] = {}

    def open_record(name: str) -> RecordBackend:
        opened[name] = RecordBackend(target_set(name))
        return opened[name]

    reason = run(write_profile(directory), open_record, output)
    assert reason == "end of stream", reason
    return {name: [list(call) for call in backend.calls] for name, backend in opened.items()}


def main() -> int:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        calls = record_run(Path(tmp))
    Path(sys.argv[1]).write_text(json.dumps(calls))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main())
