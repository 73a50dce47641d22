"""Soak: simulated input at accelerated speed through the whole pipeline, with faults injected periodically.

The input is the simulator's ``fps-demo`` routine (calibration first, then walking, leaning, firing,
crouching, jumping) played over and over for ``--duration-s`` seconds of simulated time
(``sim://SCENARIO?speed=max``, 10 sensors at 200 Hz), through the stages ``bodypad run --profile fps``
builds, with the ``log`` output writing to a reader that tracks what is held from the lines alone.
Faults, on the source clock:

- a burst of random bytes spliced into the stream every ``--corrupt-every-s`` (`CorruptBursts`);
- one sensor (the next id each time) silent for ``--dropout-s`` every ``--dropout-every-s``
  (the simulator's ``dropout=`` option: the sensor sends nothing, then resumes);
- every sensor silent for ``--all-lost-s`` every ``--all-lost-every-s``.

About four times a second of wall time the process's resident memory (RSS) and the new ticks' latencies
(chunk handed to the framer -> output call returned, `Pipeline`) are sampled. Reported: RSS at the
start, after the first window (warm-up: imports, caches, the calibration) and at the end; growth
after warm-up in MB and as the least-squares slope in MB per hour of simulated time; tick latency
p50/p99 per window of simulated time and the slope of the p99 (ms per simulated hour); inputs still
held at the end (by the output's own account and by the log lines); errors logged and crashes.

Usage: python bench/soak.py [--duration-s 3600] [--window-s S] [--json]   (CI: --duration-s 60)
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import CorruptBursts, emit_json, percentile_summary, print_table, rss_mb  # noqa: E402
from bodypad.outputs import create_backend  # noqa: E402
from bodypad.pipeline import Pipeline  # noqa: E402
from bodypad.stages import build_stages  # noqa: E402
from bodypad.transports import open_source  # noqa: E402

SENSORS = 10
RATE_HZ = 200
SCENARIO = "fps-demo"
PROFILE = "fps"
#: No sensor dropouts before this (the calibration routine plays first), seconds.
FAULTS_FROM_S = 25.0


class HeldFromLog:
    """A text stream for the log backend that keeps only what its JSON lines leave held (bounded memory)."""

    def __init__(self) -> None:
        self.held: set[str] = set()
        self.lines = 0
        self._partial = ""

    def write(self, text: str) -> int:
        self._partial += text
        *lines, self._partial = self._partial.split("\n")
        for line in lines:
            self.lines += 1
            call = json.loads(line)
            op, target = call["op"], call.get("target")
            if op == "press":
                self.held.add(target)
            elif op == "release":
                self.held.discard(target)
            elif op == "axis":
                (self.held.add if call["value"] != 0 else self.held.discard)(target)
            elif op == "hat":
                (self.held.add if (call["x"], call["y"]) != (0, 0) else self.held.discard)(target)
        return len(text)

    def flush(self) -> None:
        pass


class CountLogs(logging.Handler):
    """Counts bodypad's warnings and errors, and keeps the first few error lines."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.warnings = 0
        self.errors = 0
        self.first_errors: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        if record.levelno >= logging.ERROR:
            self.errors += 1
            if len(self.first_errors) < 5:
                self.first_errors.append(record.getMessage())
        else:
            self.warnings += 1


def soak_scenario(folder: Path, duration_s: float) -> Path:
    """A scenario file: the built-in demo's steps repeated until `duration_s` is covered."""
    import bodypad.sim

    spec = yaml.safe_load((Path(bodypad.sim.__file__).parent / "scenarios" / f"{SCENARIO}.yaml").read_text())
    steps = [s for s in spec["steps"] if s["duration_s"] != math.inf]
    lap_s = sum(s["duration_s"] for s in steps)
    spec["name"] = "soak"
    spec["steps"] = steps * max(1, math.ceil(duration_s / lap_s)) + [{"action": "idle", "duration_s": math.inf}]
    out = folder / "soak.yaml"
    out.write_text(yaml.safe_dump(spec, sort_keys=False))
    return out


def dropouts(duration_s: float, every_s: float, length_s: float, all_every_s: float,
             all_s: float) -> tuple[list[str], list[str]]:
    """`dropout=` entries: one sensor at a time every `every_s`; all of them every `all_every_s`, the first
    time halfway through that period (or through the run, when it is shorter). Returns (single, all lost)."""
    single, everyone = [], []
    t, k = FAULTS_FROM_S, 0
    while every_s > 0 and t + length_s < duration_s:
        single.append(f"{k % SENSORS}:{t:g}-{t + length_s:g}")
        t, k = t + every_s, k + 1
    t = max(FAULTS_FROM_S + 5.0, min(all_every_s, duration_s) / 2)
    while all_every_s > 0 and t + all_s < duration_s:
        everyone += [f"{sid}:{t:g}-{t + all_s:g}" for sid in range(SENSORS)]
        t += all_every_s
    return single, everyone


def slope_per_h(t_s: list[float], y: list[float]) -> float:
    """Least-squares slope of `y` against `t_s` (seconds), per hour; 0 with fewer than two distinct times."""
    n = len(t_s)
    if n < 2:
        return 0.0
    mt, my = sum(t_s) / n, sum(y) / n
    var = sum((t - mt) ** 2 for t in t_s)
    if var == 0:
        return 0.0
    return 3600.0 * sum((t - mt) * (v - my) for t, v in zip(t_s, y, strict=True)) / var


class Sampler:
    """Collects RSS and tick latencies per window of simulated time from the pipeline's status calls."""

    def __init__(self, pipeline: Pipeline, window_s: float) -> None:
        self.pipeline, self.window_s = pipeline, window_s
        self.rss: list[tuple[float, float]] = [(0.0, rss_mb())]
        self.windows: list[dict[str, float]] = []
        self._index = 0
        self._current: list[float] = []
        self._seen = 0

    def __call__(self, status: dict[str, Any]) -> None:
        self.take(float(status["t_s"]))

    def take(self, t_s: float) -> None:
        stats = self.pipeline.latency["tick"]
        new = stats.count - self._seen
        self._seen = stats.count
        self._current += stats.values_ms()[-new:] if new > 0 else []
        self.rss.append((t_s, rss_mb()))
        while t_s >= (self._index + 1) * self.window_s:
            self.close_window(t_s)

    def close_window(self, t_s: float) -> None:
        start_s = self._index * self.window_s
        w = {"start_s": start_s, "end_s": min(t_s, start_s + self.window_s), "rss_mb": round(self.rss[-1][1], 2),
             **percentile_summary(self._current)}
        self.windows.append(w)
        self._current = []
        self._index += 1
        print(f"  {w['start_s']:.0f}-{w['end_s']:.0f} s simulated: p99 {w['p99_ms']:.3g} ms, RSS {w['rss_mb']:.1f} MB",
              file=sys.stderr, flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=3600.0, help="simulated seconds (default 3600)")
    parser.add_argument("--window-s", type=float, default=None,
                        help="window for latency and memory figures, simulated seconds (default duration/12, 5-300)")
    parser.add_argument("--corrupt-every-s", type=float, default=10.0, help="a corrupt burst this often (0: none)")
    parser.add_argument("--dropout-every-s", type=float, default=45.0, help="one sensor drops out this often")
    parser.add_argument("--dropout-s", type=float, default=2.0, help="how long a sensor stays silent")
    parser.add_argument("--all-lost-every-s", type=float, default=300.0, help="every sensor drops out this often")
    parser.add_argument("--all-lost-s", type=float, default=1.5, help="how long they all stay silent")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="end with one JSON object")
    args = parser.parse_args()
    if not args.duration_s > FAULTS_FROM_S:
        parser.error(f"--duration-s must be more than {FAULTS_FROM_S:g} (the calibration routine plays first)")
    window_s = args.window_s or min(300.0, max(5.0, args.duration_s / 12))

    counter = CountLogs()
    logging.getLogger("bodypad").addHandler(counter)
    rss_start = rss_mb()
    wall0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bodypad-soak-") as tmp:
        scenario = soak_scenario(Path(tmp), args.duration_s)
        single, everyone = dropouts(args.duration_s, args.dropout_every_s, args.dropout_s, args.all_lost_every_s,
                                    args.all_lost_s)
        drops = single + everyone
        n_single, n_all_lost = len(single), len(everyone) // SENSORS
        url = (f"sim://{scenario}?speed=max&rate_hz={RATE_HZ}&sensors={SENSORS}&seed={args.seed}"
               f"&duration_s={args.duration_s:g}" + (f"&dropout={','.join(drops)}" if drops else ""))
        sim = open_source(url)
        source: Any = CorruptBursts(sim, args.corrupt_every_s, seed=args.seed) if args.corrupt_every_s > 0 else sim
        log_reader = HeldFromLog()
        stages = build_stages(sim, PROFILE, None, backend=create_backend("log", stream=log_reader))
        output = stages[-1]
        pipeline = Pipeline(source, stages, status_interval_s=0.25)  # default window: 4096 ticks per sample
        sampler = Sampler(pipeline, window_s)
        pipeline.on_status = sampler
        setup_s = time.perf_counter() - wall0
        crash = None
        run0 = time.perf_counter()
        try:
            summary = pipeline.run()
            reason = summary.reason
        except Exception as exc:  # the soak reports a crash instead of dying with it
            crash = f"{type(exc).__name__}: {exc}"
            reason = "crashed"
        run_wall_s = time.perf_counter() - run0
        simulated_s = float(sim.now_s())
        sampler.take(simulated_s)
        if sampler._current:
            sampler.close_window(simulated_s)
    status = pipeline.status()
    logging.getLogger("bodypad").removeHandler(counter)

    held_output = sorted(output.status()["held"])
    held_log = sorted(log_reader.held)
    warm_t = window_s
    after = [(t, m) for t, m in sampler.rss if t >= warm_t] or sampler.rss[-1:]
    rss_warm = after[0][1]
    rss_end = sampler.rss[-1][1]
    rss_slope = slope_per_h([t for t, _ in after], [m for _, m in after])
    windows = sampler.windows
    full = [w for w in windows if w["count"] > 0]
    p99_slope = slope_per_h([(w["start_s"] + w["end_s"]) / 2 for w in full], [w["p99_ms"] for w in full])
    framer = status["framer"]
    sensors_dropped = sum(s["device_dropped"] for s in status["sensors"])
    frames_bad = sum(v for k, v in framer.items() if k.endswith("_errors") or k in ("unknown_types", "oversize"))
    features = status["stages"].get("features", {})
    out_status = output.status()
    errors = counter.errors + (1 if crash else 0)

    print(f"input: sim://soak (the {SCENARIO} routine repeated), {simulated_s:.0f} s simulated in {run_wall_s:.1f} s "
          f"wall ({simulated_s / max(run_wall_s, 1e-9):.2f}x real time; setup {setup_s:.1f} s), ended: {reason}")
    print(f"faults: {getattr(source, 'bursts', 0)} corrupt bursts ({getattr(source, 'bytes_injected', 0)} bytes), "
          f"{n_single} single-sensor dropouts, {n_all_lost} with every sensor lost; framer: "
          f"{framer['frames_ok']} frames ok, {frames_bad} bad, {framer['resyncs']} resyncs, "
          f"{framer['bytes_discarded']} bytes discarded; the sensors counted {sensors_dropped} samples they could "
          "not send")
    print(f"output: {out_status['events']} events, {out_status['stalls']} stalls; held at end: output says "
          f"{held_output or 'nothing'}, the log lines say {held_log or 'nothing'}; "
          f"{counter.warnings} warnings, {counter.errors} errors logged" + (f"; CRASH: {crash}" if crash else ""))
    for line in counter.first_errors:
        print(f"  error: {line}")
    print(f"\nper window of {window_s:g} s simulated: tick latency (ms) and RSS at the window's end")
    print_table(["window", "ticks", "p50_ms", "p99_ms", "max_ms", "rss_mb"],
                [[f"{w['start_s']:.0f}-{w['end_s']:.0f} s", w["count"], w["p50_ms"], w["p99_ms"], w["max_ms"],
                  w["rss_mb"]] for w in windows])
    print(f"\nRSS: {rss_start:.1f} MB at start, {rss_warm:.1f} MB after the first window, {rss_end:.1f} MB at the end "
          f"({rss_end - rss_warm:+.2f} MB; slope {rss_slope:+.2f} MB per simulated hour)")
    first_p99, last_p99 = (full[0]["p99_ms"], full[-1]["p99_ms"]) if full else (0.0, 0.0)
    print(f"p99 latency: first window {first_p99:.3g} ms, last {last_p99:.3g} ms, slope {p99_slope:+.3g} ms per "
          "simulated hour")
    if args.json:
        emit_json({
            "simulated_s": round(simulated_s, 3), "wall_s": round(run_wall_s, 3), "setup_s": round(setup_s, 3),
            "x_realtime": round(simulated_s / max(run_wall_s, 1e-9), 3), "ended": reason,
            "rss_start_mb": round(rss_start, 2), "rss_after_warmup_mb": round(rss_warm, 2),
            "rss_end_mb": round(rss_end, 2), "rss_growth_mb": round(rss_end - rss_warm, 3),
            "rss_growth_mb_per_h": round(rss_slope, 3),
            "window_s": window_s, "windows": len(windows),
            "p99_ms_first_window": full[0]["p99_ms"] if full else None,
            "p99_ms_last_window": full[-1]["p99_ms"] if full else None,
            "p99_ms_max_window": max((w["p99_ms"] for w in full), default=None),
            "p99_ms_slope_per_h": round(p99_slope, 4),
            "p50_ms_first_window": full[0]["p50_ms"] if full else None,
            "p50_ms_last_window": full[-1]["p50_ms"] if full else None,
            "p99_ms_per_window": [w["p99_ms"] for w in windows],
            "held_at_end": len(set(held_output) | set(held_log)), "held_at_end_output": held_output,
            "held_at_end_log": held_log, "errors": errors, "warnings": counter.warnings, "crashed": crash is not None,
            "corrupt_bursts": getattr(source, "bursts", 0), "sensor_dropouts": n_single,
            "all_lost": n_all_lost,
            "frames_bad": frames_bad, "resyncs": framer["resyncs"], "bytes_discarded": framer["bytes_discarded"],
            "events": out_status["events"], "stalls": out_status["stalls"], "ticks": pipeline.ticks,
            "sensor_dropped_samples": sensors_dropped, "stale_features_at_end": len(features.get("stale", [])),
        })
    return 1 if crash or held_output or held_log else 0


if __name__ == "__main__":
    raise SystemExit(main())
