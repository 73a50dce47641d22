"""A small bodypad run that holds one key until it is stopped, for the SIGTERM test inside the uinput VM.

    python hold_key.py OUTPUT KEY [SETTLE_S]

The X11 signal tests run the real ``bodypad run`` (test_run_x11.py); under the VM's emulated CPU
that command's start-up (numpy, scipy, the simulator: ~18 s alone) is too slow, so this builds the
part that matters for a signal, the way ``bodypad run`` does: a `Pipeline` whose last stage is an
`OutputStage`, with the command's own signal handling (`bodypad.cli.run._stop_on_signals`: SIGTERM
and the first Ctrl-C stop the pipeline cleanly), on a tiny frame source (`TickSource`, 100 Hz).
A stage presses KEY on the first tick and then emits nothing. Prints ``HOLDING`` when the press has
been applied, and the run summary's reason as JSON when the run ends.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from bodypad.cli.run import _stop_on_signals
from bodypad.events import Press
from bodypad.outputs import OutputStage, create_backend
from bodypad.pipeline import Pipeline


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
    output, key = sys.argv[1], sys.argv[2]
    options = {"settle_s": float(sys.argv[3])} if len(sys.argv) > 3 else {}
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from tests.support.outputs import TickSource

    backend = create_backend(output, **options)
    pipeline = Pipeline(TickSource(rate_hz=100), [HoldStage(key), OutputStage(backend), Announce()])
    with _stop_on_signals(pipeline.stop):
        summary = pipeline.run(duration_s=60)
    print(json.dumps({"reason": summary.reason, "held_after": sorted(backend.held.targets())}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
