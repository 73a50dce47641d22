"""Whole-pipeline latency: 10 sensors at 200 Hz, decode -> fusion -> skeleton -> features -> rules -> output.

The input is the simulator's ``fps-demo`` scenario (calibration routine, then walking, leaning, firing,
crouching, jumping; real wire frames), recorded once to a ``.bpr`` session with ``sim://...?speed=max``.
Then, in this one process:

1. Real-time run: ``replay://SESSION?speed=1`` through the stages ``bodypad run --profile fps`` builds
   (`bodypad.stages.build_stages`: vqf fusion, skeleton calibrating from the scenario's routine, features,
   the fps rules, the output stage on the ``log`` backend writing to /dev/null, or ``record``). Per
   tick, `Pipeline` times the span from the first chunk handed to the framer to the output stage's
   call returning (``tick``), and each step on its own. A tick is one chunk, i.e. one 200 Hz frame of
   all 10 sensors, unless the stages fell behind and a backlog was folded into one tick (reported as
   chunks per tick). ``age_at_output`` adds the wait before that: the source clock's age of the
   newest sample when the output call returned. CPU is this process's CPU time (all threads) over
   the wall time of the run, as a fraction of one core.
2. Throughput: the same session through freshly built stages with ``replay://SESSION?speed=max``,
   run as ``bodypad run`` runs it; the factor is recorded seconds per wall second, the median of
   ``--replay-runs`` runs (each one listed in ``replay_runs_x_realtime``). At full speed a replay
   poses once per 20 ms of recording (its ``tick_ms`` default; every sample is still decoded and
   fused, each read's samples per sensor in one call) and, given a second CPU, reads, decodes and
   fuses in a second process while this one poses (`bodypad.pipeline.split`; ``replay_front_process``
   says whether it did). ``replay_one_process_x_realtime`` is the same replay kept in one process
   (``replay_one_process_same_calls``: the same output calls), ``replay_per_chunk_x_realtime`` the
   same with ``tick_ms=0`` (a pose per recorded chunk, as the real-time run makes them), and
   ``replay_same_events`` says whether that replay sent the same presses and releases in the same
   order. CPU figures of a split replay add both processes.
3. Decode only: every recorded chunk fed to a fresh `Framer` (framing, COBS, CRC, packet decode),
   one timing per chunk: ``decode_only_p99_ms``. The pipeline's own ``decode`` step (framer plus the
   sensor table) in the real-time run is ``pipeline_decode_p99_ms``.

On a shared machine the wall-clock figures include time other processes had the CPU (a descheduled
process waits out their time slices, ~4 ms each on Linux); ``stages_cpu_*`` (the pipeline thread's
CPU time for the stages of a tick), ``decode_only_cpu_p99_ms`` and ``replay_x_realtime_per_cpu_s``
(recorded seconds per CPU second at full speed) leave that out.

``--profile-top N`` also runs the session at full speed under cProfile and prints the N functions
with the most own time, and the cumulative time of each stage's ``process`` per tick.

Usage: python bench/latency.py [--duration-s 60] [--backend log|record] [--replay-runs 3] [--profile-top 25] [--json]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import emit_json, percentile_summary, print_table, record_source  # noqa: E402
from bodypad.files.session import read_session  # noqa: E402
from bodypad.outputs import create_backend  # noqa: E402
from bodypad.pipeline import Pipeline, Tick  # noqa: E402
from bodypad.protocol import Framer  # noqa: E402
from bodypad.stages import build_stages  # noqa: E402
from bodypad.transports import open_source  # noqa: E402

SENSORS = 10
RATE_HZ = 200
SCENARIO = "fps-demo"
PROFILE = "fps"


class Stamp:
    """First stage: remembers the tick's source time and this thread's CPU clock, passes the tick on unchanged."""

    name = "stamp"

    def __init__(self) -> None:
        self.t_s = 0.0
        self.cpu_s = 0.0

    def process(self, value: Tick) -> Tick:
        self.t_s = value.t_s
        self.cpu_s = time.thread_time()
        return value

    def close(self) -> None:
        pass


class Age:
    """Last stage: the source clock's age of the tick's newest data when the output call has returned, and
    the pipeline thread's CPU time for the stages of the tick (not counting time other processes had)."""

    name = "age"

    def __init__(self, source: Any, stamp: Stamp) -> None:
        self.source, self.stamp = source, stamp
        self.ms: list[float] = []
        self.cpu_ms: list[float] = []

    def process(self, value: Any) -> Any:
        self.cpu_ms.append((time.thread_time() - self.stamp.cpu_s) * 1000.0)
        self.ms.append((self.source.now_s() - self.stamp.t_s) * 1000.0)
        return value

    def close(self) -> None:
        pass


def press_release(backend: Any) -> list[tuple[str, str]]:
    """The presses and releases a record backend received, in order (other calls left out)."""
    return [(c[0], c[1]) for c in getattr(backend, "calls", ()) if c[0] in ("press", "release")]


def make_backend(name: str, sink: io.TextIOBase) -> Any:
    return create_backend("log", stream=sink) if name == "log" else create_backend("record")


def run_session(url: str, backend_name: str, window: int, sink: io.TextIOBase, probe: bool = False,
                split_front: bool = True) -> tuple[Pipeline, Any, float, float, Age | None, Any]:
    """Run the fps stages on `url` as ``bodypad run`` does (`split_front`: a full-speed replay's front in a
    second process where possible); the pipeline, its summary, wall and CPU seconds (this process and
    the front process), the age probe and the output backend."""
    source = open_source(url)
    backend = make_backend(backend_name, sink)
    stages: list[Any] = build_stages(source, PROFILE, None, backend=backend)
    age = None
    if probe:
        stamp = Stamp()
        age = Age(source, stamp)
        stages = [stamp, *stages, age]
    pipeline = Pipeline(source, stages, latency_window=window, split_front=split_front)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    summary = pipeline.run()
    wall_s, cpu_s = time.perf_counter() - wall0, time.process_time() - cpu0
    front = pipeline.front_process
    return pipeline, summary, wall_s, cpu_s + (front.cpu_s or 0.0 if front is not None else 0.0), age, backend


def replay_runs(url: str, backend_name: str, sink: io.TextIOBase, runs: int,
                split_front: bool = True) -> tuple[list[float], Any]:
    """`runs` full-speed replays of `url`, each with freshly built stages: the wall seconds of each
    (sorted) and the median run's (wall seconds, CPU seconds, pipeline, output backend)."""
    results = []
    for _ in range(runs):
        pipeline, _, wall_s, cpu_s, _, backend = run_session(url, backend_name, 16, sink, split_front=split_front)
        results.append((wall_s, cpu_s, pipeline, backend))
    results.sort(key=lambda r: r[0])
    return [r[0] for r in results], results[len(results) // 2]


def decode_only_ms(session_path: Path, passes: int = 3) -> tuple[list[float], list[float]]:
    """Per-chunk `Framer.feed` wall and thread-CPU times over the session; the pass with the lowest wall p99."""
    best: tuple[list[float], list[float]] = ([], [])
    chunks = list(read_session(session_path).chunks())
    for _ in range(passes):
        framer = Framer()
        wall, cpu = [], []
        for chunk in chunks:
            start, start_cpu = time.perf_counter(), time.thread_time()
            framer.feed(chunk.data)
            cpu.append((time.thread_time() - start_cpu) * 1000.0)
            wall.append((time.perf_counter() - start) * 1000.0)
        if not best[0] or percentile_summary(wall)["p99_ms"] < percentile_summary(best[0])["p99_ms"]:
            best = (wall, cpu)
    return best


def _label(file: str, line: int, func: str) -> str:
    path = Path(file)
    return f"{path.parent.name}/{path.name}:{line}:{func}" if path.parent.name else f"{file}:{func}"


def profile_session(url: str, backend_name: str, sink: io.TextIOBase, top: int) -> None:
    """Run `url` at full speed under cProfile; print the costliest functions and each stage's share, per tick."""
    profiler = cProfile.Profile()
    profiler.enable()
    pipeline, _, wall, _, _, _ = run_session(url, backend_name, 16, sink)
    profiler.disable()
    raw = pstats.Stats(profiler).stats  # type: ignore[attr-defined]
    ticks = max(pipeline.ticks, 1)
    print(f"\ncProfile of the same session at speed=max ({ticks} ticks, {wall:.1f} s wall under the profiler)")
    total = sum(v[2] for v in raw.values()) or 1.0
    rows = sorted(((v[2], v[3], v[1], _label(*k)) for k, v in raw.items()), reverse=True)[:top]
    print(f"own time per tick by function (top {top}; own % of all profiled time)")
    print_table(["function", "calls/tick", "own us/tick", "own %", "cum us/tick"],
                [[name, calls / ticks, own * 1e6 / ticks, 100 * own / total, cum * 1e6 / ticks]
                 for own, cum, calls, name in rows])
    steps = [("decode (Framer.feed)", pipeline.framer.feed)] + [(f"stage {s.name}", s.process)
                                                                 for s in pipeline.stages]
    stage_rows = []
    for label, method in steps:
        code = method.__func__.__code__  # type: ignore[attr-defined]
        key = (code.co_filename, code.co_firstlineno, code.co_name)
        if key in raw:
            stage_rows.append([label, raw[key][3] * 1e6 / ticks, 100 * raw[key][3] / total])
    print("\ncumulative time per tick of each step")
    print_table(["step", "cum us/tick", "% of all"], stage_rows)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=60.0,
                        help="seconds of input (the real-time run takes this long; default 60, fps-demo is 56.5)")
    parser.add_argument("--backend", choices=("log", "record"), default="log", help="output backend (default log)")
    parser.add_argument("--profile-top", type=int, default=0, metavar="N",
                        help="also profile a full-speed run and print the N costliest functions")
    parser.add_argument("--replay-runs", type=int, default=3, metavar="N",
                        help="full-speed replays to take the median of (default 3)")
    parser.add_argument("--json", action="store_true", help="end with one JSON object")
    args = parser.parse_args()
    if not args.duration_s > 0:
        parser.error("--duration-s must be more than 0")
    if args.replay_runs < 1:
        parser.error("--replay-runs must be at least 1")

    with tempfile.TemporaryDirectory(prefix="bodypad-latency-") as tmp, open(os.devnull, "w") as sink:
        session = Path(tmp) / "input.bpr"
        sim_url = f"sim://{SCENARIO}?speed=max&rate_hz={RATE_HZ}&sensors={SENSORS}&duration_s={args.duration_s:g}"
        chunks = record_source(sim_url, session)
        span_s = chunks[-1].t_s - chunks[0].t_s
        window = len(chunks) + 16
        print(f"input: {sim_url} recorded to a session: {len(chunks)} chunks over {span_s:.1f} s")

        pipeline, summary, wall_s, cpu_s, age, _ = run_session(f"replay://{session}?speed=1", args.backend, window,
                                                            sink, probe=True)
        tick = percentile_summary(pipeline.latency["tick"].values_ms())
        steps = {name: percentile_summary(stats.values_ms()) for name, stats in pipeline.latency.items()}
        age_summary = percentile_summary(age.ms if age is not None else [])
        stages_cpu = percentile_summary(age.cpu_ms if age is not None else [])
        calibration = summary.status["stages"]["skeleton"]["calibration"]["state"]
        output = summary.status["stages"]["output"]

        decode_wall, decode_thread = decode_only_ms(session)
        decode, decode_cpu = percentile_summary(decode_wall), percentile_summary(decode_thread)
        fast_walls, (fast_wall_s, fast_cpu_s, fast, fast_out) = replay_runs(
            f"replay://{session}?speed=max", args.backend, sink, args.replay_runs)
        replay_x = span_s / fast_wall_s
        tick_ms = fast.source.tick_s * 1000.0
        split = fast.front_process is not None
        one_walls, (one_wall_s, one_cpu_s, _, one_out) = replay_runs(
            f"replay://{session}?speed=max", args.backend, sink, args.replay_runs, split_front=False)
        per_chunk, _, chunk_wall_s, chunk_cpu_s, _, chunk_out = run_session(
            f"replay://{session}?speed=max&tick_ms=0", args.backend, 16, sink)
        same_events = same_split = None
        if args.backend == "record":
            same_events = press_release(fast_out) == press_release(chunk_out)
            same_split = fast_out.calls == one_out.calls
        if args.profile_top > 0:
            profile_session(f"replay://{session}?speed=max", args.backend, sink, args.profile_top)

    print(f"\nreal-time run (replay speed=1): {wall_s:.1f} s wall, {pipeline.ticks} ticks for {pipeline.chunks} "
          f"chunks ({pipeline.chunks / max(pipeline.ticks, 1):.2f} per tick), {pipeline.dropped_chunks} stale "
          f"chunks dropped; calibration {calibration}; output {output['events']} events, held at end "
          f"{output['held']}")
    print("per tick, milliseconds (tick = chunk handed to the framer -> output call returned)")
    rows = [[name, s["count"], s["p50_ms"], s["p99_ms"], s["max_ms"], s["mean_ms"]] for name, s in steps.items()
            if name not in ("stamp", "age")]
    rows.append(["age_at_output (source clock)", age_summary["count"], age_summary["p50_ms"], age_summary["p99_ms"],
                 age_summary["max_ms"], age_summary["mean_ms"]])
    rows.append(["stages, thread CPU time", stages_cpu["count"], stages_cpu["p50_ms"], stages_cpu["p99_ms"],
                 stages_cpu["max_ms"], stages_cpu["mean_ms"]])
    rows.append(["decode only (Framer.feed per chunk)", decode["count"], decode["p50_ms"], decode["p99_ms"],
                 decode["max_ms"], decode["mean_ms"]])
    rows.append(["decode only, thread CPU time", decode_cpu["count"], decode_cpu["p50_ms"], decode_cpu["p99_ms"],
                 decode_cpu["max_ms"], decode_cpu["mean_ms"]])
    print_table(["step", "count", "p50_ms", "p99_ms", "max_ms", "mean_ms"], rows)
    cpu_frac = cpu_s / wall_s
    print(f"CPU: {cpu_s:.2f} s over {wall_s:.2f} s wall = {cpu_frac:.3f} of one core")
    where = "reading, decoding and fusion in a second process" if split else "one process (no second CPU here)"
    print(f"throughput (replay speed=max, same session, a pose per {tick_ms:g} ms, {where}; median of "
          f"{len(fast_walls)} runs): {span_s:.1f} s in {fast_wall_s:.2f} s wall = {replay_x:.1f}x real time "
          f"(runs: {', '.join(f'{span_s / w:.1f}x' for w in fast_walls)}; {fast.ticks} ticks, {fast_cpu_s:.2f} s CPU "
          f"in both processes: {span_s / fast_cpu_s:.1f}x real time per CPU second)")
    print(f"  in one process: {one_wall_s:.2f} s wall = {span_s / one_wall_s:.1f}x real time (median of "
          f"{len(one_walls)}; {span_s / one_cpu_s:.1f}x per CPU second)"
          + ("" if same_split is None else f"; the same output calls as split: {same_split}"))
    print(f"  with tick_ms=0 (a pose per recorded chunk): {chunk_wall_s:.2f} s wall = {span_s / chunk_wall_s:.1f}x "
          f"real time ({per_chunk.ticks} ticks, {span_s / chunk_cpu_s:.1f}x per CPU second)"
          + ("" if same_events is None else f"; same presses and releases as at tick_ms={tick_ms:g}: {same_events}"))
    print(f"expected by issue 11: p99 well under 2 ms ({'met' if tick['p99_ms'] < 2.0 else 'NOT met'}), replay at "
          f"least 50x real time ({'met' if replay_x >= 50 else 'NOT met'})")
    if args.json:
        emit_json({
            "sensors": SENSORS, "rate_hz": RATE_HZ,
            "p50_ms": tick["p50_ms"], "p99_ms": tick["p99_ms"], "max_ms": tick["max_ms"],
            "cpu_frac": round(cpu_frac, 4), "replay_x_realtime": round(replay_x, 2),
            "decode_only_p99_ms": decode["p99_ms"], "decode_only_p50_ms": decode["p50_ms"],
            "decode_only_cpu_p99_ms": decode_cpu["p99_ms"],
            "replay_source": "the sim input recorded to .bpr, played with replay://...?speed=max",
            "input_s": round(span_s, 3), "wall_s": round(wall_s, 3), "ticks": pipeline.ticks,
            "chunks": pipeline.chunks, "dropped_chunks": pipeline.dropped_chunks,
            "mean_ms": tick["mean_ms"], "age_at_output_p50_ms": age_summary["p50_ms"],
            "age_at_output_p99_ms": age_summary["p99_ms"],
            "pipeline_decode_p99_ms": steps["decode"]["p99_ms"],
            "replay_x_realtime_per_cpu_s": round(span_s / fast_cpu_s, 2), "replay_tick_ms": tick_ms,
            "replay_per_chunk_x_realtime": round(span_s / chunk_wall_s, 2),
            "replay_per_chunk_x_realtime_per_cpu_s": round(span_s / chunk_cpu_s, 2),
            "replay_same_events": same_events, "replay_front_process": split,
            "replay_runs_x_realtime": [round(span_s / w, 2) for w in fast_walls],
            "replay_one_process_x_realtime": round(span_s / one_wall_s, 2),
            "replay_one_process_x_realtime_per_cpu_s": round(span_s / one_cpu_s, 2),
            "replay_one_process_same_calls": same_split,
            "stages_cpu_p50_ms": stages_cpu["p50_ms"], "stages_cpu_p99_ms": stages_cpu["p99_ms"],
            "stage_p50_ms": {k: v["p50_ms"] for k, v in steps.items() if k not in ("decode", "tick", "stamp", "age")},
            "stage_p99_ms": {k: v["p99_ms"] for k, v in steps.items() if k not in ("decode", "tick", "stamp", "age")},
            "backend": args.backend, "profile": PROFILE, "scenario": SCENARIO, "calibration": calibration,
            "held_at_end": len(output["held"]), "events": output["events"],
        })
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
