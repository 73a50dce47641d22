"""A bodypad run that holds one key until it is stopped, for the signal tests (a real process, real signals).

    python hold_key.py OUTPUT KEY [SETTLE_S] [--light]

Builds what `bodypad run --output OUTPUT` will build: a `Pipeline` on ``sim://still`` whose last
stage is an `OutputStage`, with the CLI's own signal handling (`bodypad.cli._stop_on_signals`:
SIGTERM and the first Ctrl-C stop the pipeline cleanly). A stage presses KEY on the first tick
and then emits nothing. ``--light`` replaces the simulator with a tiny frame source (no numpy or
scipy to import: an emulated VM takes ~18 s for those). Prints ``HOLDING`` when the press has been
applied, and the run summary's reason as JSON when the run ends.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from bodypad.cli import _stop_on_signals
from bodypad.events import Press
from bodypad.outputs import OutputStage, create_backend
from bodypad.pipeline import Pipeline
from bodypad.transports import open_source


class HoldStage:
    name = "hold"

    def __init__(self, key: str) -> None:
        self.key = key
        self.ticks = 0

    def process(self, value: object) -> list:
        self.ticks += 1
        return [Press(self.key)] if self.ticks == 1 else []

    def close(self) -> None:
        pass


class Announce:
    """After the output stage: says once that the press went out."""

    name = "announce"

    def __init__(self) -> None:
        self.done = False

    def process(self, value: object) -> object:
        if not self.done:
            self.done = True
            print("HOLDING", flush=True)
        return value

    def close(self) -> None:
        pass


def main() -> int:
    args = [a for a in sys.argv[1:] if a != "--light"]
    output, key = args[0], args[1]
    options = {"settle_s": float(args[2])} if len(args) > 2 else {}
    if "--light" in sys.argv:
        sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
        from tests.outputs.helpers import TickSource

        source = TickSource(rate_hz=100)
    else:
        source = open_source("sim://still?sensors=1&rate_hz=100")
    backend = create_backend(output, **options)
    pipeline = Pipeline(source, [HoldStage(key), OutputStage(backend), Announce()])
    with _stop_on_signals(pipeline.stop):
        summary = pipeline.run(duration_s=60)
    print(json.dumps({"reason": summary.reason, "held_after": sorted(backend.held.targets())}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
