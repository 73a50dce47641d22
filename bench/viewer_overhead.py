"""Pipeline latency with and without the live viewer (issue 8: within 10 % with a page connected).

The FPS demo runs through the whole pipeline (fusion, skeleton with calibration, features, rules,
in-memory output) as fast as possible, twice: without a viewer, then with `ViewerServer` +
`ViewerFeed` wired as `bodypad run --viewer` wires them and a client reading the SSE stream the
whole time. Per-tick wall time (p50, p99) and total wall time are compared.

Usage: python bench/viewer_overhead.py [--seconds 45] [--json]
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import emit_json, print_table  # noqa: E402
from bodypad.outputs import create_backend  # noqa: E402
from bodypad.pipeline import Pipeline  # noqa: E402
from bodypad.stages import build_stages  # noqa: E402
from bodypad.transports import open_source  # noqa: E402


def _read_stream(url: str, stop: threading.Event, counts: dict[str, int]) -> None:
    with urllib.request.urlopen(url + "stream", timeout=10) as response:
        while not stop.is_set():
            line = response.readline()
            if not line:
                break
            if line.startswith(b"event: frame"):
                counts["frames"] += 1


def run(seconds: float, viewer: bool) -> dict[str, Any]:
    source = open_source(f"sim://fps-demo?speed=max&duration_s={seconds:g}")
    stages = build_stages(source, "fps", None, backend=create_backend("record"))
    server = None
    stop = threading.Event()
    counts = {"frames": 0}
    if viewer:
        from bodypad.viewer import ViewerFeed, ViewerServer

        server = ViewerServer(port=0).start()
    pipeline = Pipeline(source, stages)
    client = None
    if server is not None:
        pipeline.add_observer(ViewerFeed(server).attach(pipeline))
        client = threading.Thread(target=_read_stream, args=(server.url, stop, counts), daemon=True)
        client.start()
        time.sleep(0.2)
    started = time.perf_counter()
    summary = pipeline.run()
    wall_s = time.perf_counter() - started
    stop.set()
    if server is not None:
        server.close()
    tick = summary.status["latency"]["tick"]
    return {"wall_s": round(wall_s, 2), "tick_p50_ms": tick["p50_ms"], "tick_p99_ms": tick["p99_ms"],
            "ticks": tick["count"], "frames_streamed": counts["frames"]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=45.0, help="simulated seconds of the FPS demo")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    without = run(args.seconds, viewer=False)
    with_viewer = run(args.seconds, viewer=True)
    ratio = with_viewer["tick_p50_ms"] / without["tick_p50_ms"] if without["tick_p50_ms"] else None
    print(f"pipeline latency with and without the viewer, sim://fps-demo, {args.seconds:g} s simulated")
    print_table(["run", "ticks", "tick p50 ms", "tick p99 ms", "wall s", "frames streamed"],
                [[name, r["ticks"], r["tick_p50_ms"], r["tick_p99_ms"], r["wall_s"], r["frames_streamed"]]
                 for name, r in (("without viewer", without), ("with viewer + client", with_viewer))])
    if ratio is not None:
        print(f"p50 ratio {ratio:.3f} ({'within' if ratio <= 1.10 else 'OVER'} the 10 % budget)")
    if args.json:
        emit_json({"without_viewer": without, "with_viewer": with_viewer,
                   "p50_ratio": None if ratio is None else round(ratio, 3),
                   "within_10pct": None if ratio is None else ratio <= 1.10})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
