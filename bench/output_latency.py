"""Time from a rule firing to the output backend's call returning, per backend available here.

Two figures per backend, both what the pipeline does on every tick:

- ``rule_to_return`` (the headline): one tick of the rules stage and the output stage, timed from
  the features reaching `RulesStage.process` (the engine evaluates the rule, which fires) to
  `OutputStage.process` returning (the event validated, applied to the backend and synced). The
  profile is one rule: ``gait.walking`` holds W (keyboard and mouse backends), or the chest lean
  sets the left stick (gamepad); the feature flips every tick, so every tick fires.
- ``backends``: from the event to `OutputStage.process([event])` returning (without the engine).

Backends that cannot work on this machine are listed with the reason. pynput needs an X display: without
DISPLAY, a private Xvfb is started when Xvfb is installed. The uinput backends need /dev/uinput
(run this inside the VM of tests/outputs/run_in_vm.sh to measure them on a machine without it).

References measured in the same run, without bodypad in between: ``pynput_raw`` (a pynput keyboard
Controller's press/release), ``evdev_raw`` (python-evdev UInput write + syn).

Usage: python bench/output_latency.py [--events 2000] [--json]
"""

from __future__ import annotations

import argparse
import io
import math
import os
import select
import shutil
import subprocess
import sys
import time
from collections.abc import Callable

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))

from _common import emit_json, print_table  # noqa: E402
from bodypad.errors import BodypadError  # noqa: E402
from bodypad.events import Press, Release, SetAxis  # noqa: E402
from bodypad.outputs import OutputStage, create_backend  # noqa: E402
from bodypad.pipeline.values import FeatureTick  # noqa: E402
from bodypad.rules import RulesStage, make_frame, profile_from_text  # noqa: E402
from bodypad.rules.frame import as_frame  # noqa: E402

#: The one-rule profiles of ``rule_to_return``: a key for keyboard and mouse backends, an axis for the gamepad.
RULE_PROFILES = {
    "key": ("bodypad_profile: 1\nrules:\n  - {name: walk, when: {feature: gait.walking}, do: {key: w}}\n",
            "gait.walking", (True, False)),
    "axis": ("bodypad_profile: 1\nrules:\n  - {name: roll, analog: {feature: torso.lean_roll_deg, gain: 0.1}, "
             "do: {gamepad_axis: left_x}}\n", "torso.lean_roll_deg", (5.0, -5.0)),
}


def summary(durations_s: list[float]) -> dict[str, float]:
    ms = sorted(d * 1000.0 for d in durations_s)
    pick = lambda q: ms[min(len(ms) - 1, max(0, math.ceil(q * len(ms)) - 1))]  # noqa: E731
    return {"count": len(ms), "p50_ms": round(pick(0.5), 4), "p99_ms": round(pick(0.99), 4),
            "max_ms": round(ms[-1], 4), "mean_ms": round(sum(ms) / len(ms), 4)}


def time_calls(calls: list[Callable[[], object]], n: int) -> list[float]:
    durations = []
    for i in range(n):
        call = calls[i % len(calls)]
        start = time.perf_counter()
        call()
        durations.append(time.perf_counter() - start)
    return durations


def start_xvfb() -> subprocess.Popen | None:
    """Start a private Xvfb and set DISPLAY, when there is no display and Xvfb exists."""
    exe = shutil.which("Xvfb")
    if os.environ.get("DISPLAY") or exe is None:
        return None
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(write_fd), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
                            pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_fd)
    text = b""
    while not text.endswith(b"\n") and select.select([read_fd], [], [], 10.0)[0]:
        chunk = os.read(read_fd, 64)
        if not chunk:
            break
        text += chunk
    os.close(read_fd)
    if text.strip().isdigit():
        os.environ["DISPLAY"] = f":{int(text)}"
        return proc
    proc.terminate()
    return None


def backend_options(name: str) -> dict[str, object]:
    options: dict[str, object] = {}
    if name == "log":
        options["stream"] = io.StringIO()  # the JSON formatting and write, without a terminal in the way
    if name in ("uinput", "gamepad"):
        options["settle_s"] = 0.0
    return options


def bench_rule(name: str, n: int) -> dict[str, float]:
    """Features into the rules stage -> the output stage returned, every tick firing the one rule."""
    text, feature, values = RULE_PROFILES["axis" if name == "gamepad" else "key"]
    rules = RulesStage(profile_from_text(text, "<bench>"))
    stage = OutputStage(create_backend(name, **backend_options(name)), stall_release_s=None)
    # frames in the engine's layout, as the features stage hands them on (a plain mapping is read by name)
    ticks = [FeatureTick(0.0, as_frame(make_frame({feature: value}), rules.engine.layout)) for value in values]
    count = [0]

    def one_tick(tick: FeatureTick) -> None:
        fired = stage.process(rules.process(tick))
        count[0] += len(fired)

    try:
        time_calls([lambda t=t: one_tick(t) for t in ticks], min(n, 50))  # warm up (the first tick arms the rule)
        count[0] = 0
        result = summary(time_calls([lambda t=t: one_tick(t) for t in ticks], n))
    finally:
        stage.close()
    if count[0] != n:
        raise RuntimeError(f"{name}: the rule fired {count[0]} times in {n} ticks, expected every tick")
    return result


def bench_backend(name: str, n: int) -> dict[str, float]:
    stage = OutputStage(create_backend(name, **backend_options(name)), stall_release_s=None)
    if name == "gamepad":
        events = [[SetAxis("left_x", 0.5)], [SetAxis("left_x", -0.5)]]
    else:
        events = [[Press("w")], [Release("w")]]
    try:
        time_calls([lambda e=e: stage.process(e) for e in events], min(n, 50))  # warm up
        return summary(time_calls([lambda e=e: stage.process(e) for e in events], n))
    finally:
        stage.close()


def bench_pynput_raw(n: int) -> dict[str, float]:
    import pynput.keyboard

    keyboard = pynput.keyboard.Controller()
    return summary(time_calls([lambda: keyboard.press("w"), lambda: keyboard.release("w")], n))


def bench_evdev_raw(n: int) -> dict[str, float]:
    import evdev
    from evdev import ecodes as e

    with evdev.UInput({e.EV_KEY: [e.KEY_W]}, name="bodypad bench raw") as ui:
        def press() -> None:
            ui.write(e.EV_KEY, e.KEY_W, 1)
            ui.syn()

        def release() -> None:
            ui.write(e.EV_KEY, e.KEY_W, 0)
            ui.syn()

        return summary(time_calls([press, release], n))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--events", type=int, default=2000, help="events timed per backend")
    parser.add_argument("--json", action="store_true", help="end with one JSON object")
    args = parser.parse_args()
    xvfb = start_xvfb()
    results: dict[str, dict[str, float]] = {}
    rule_results: dict[str, dict[str, float]] = {}
    reference: dict[str, dict[str, float]] = {}
    skipped: dict[str, str] = {}
    try:
        for name in ("record", "log", "pynput", "uinput", "gamepad"):
            try:
                rule_results[name] = bench_rule(name, args.events)
                results[name] = bench_backend(name, args.events)
            except BodypadError as exc:
                skipped[name] = str(exc)
        if "pynput" in results:
            reference["pynput_raw"] = bench_pynput_raw(args.events)
        if "uinput" in results:
            reference["evdev_raw"] = bench_evdev_raw(args.events)
    finally:
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait()
    columns = ["backend", "kind", "events", "p50_ms", "p99_ms", "max_ms"]
    print("rule fired (features into the rules stage) -> OutputStage.process() returned, milliseconds")
    print_table(columns, [[name, "bodypad", r["count"], r["p50_ms"], r["p99_ms"], r["max_ms"]]
                          for name, r in rule_results.items()])
    print()
    rows = [[name, "bodypad", r["count"], r["p50_ms"], r["p99_ms"], r["max_ms"]] for name, r in results.items()]
    rows += [[name, "reference", r["count"], r["p50_ms"], r["p99_ms"], r["max_ms"]] for name, r in reference.items()]
    print("event -> OutputStage.process() returned (validate, apply, sync), milliseconds")
    print_table(columns, rows)
    for name, reason in skipped.items():
        print(f"skipped {name}: {reason}")
    if args.json:
        emit_json({"backends": results, "rule_to_return": rule_results, "reference": reference, "skipped": skipped,
                   "display": os.environ.get("DISPLAY", ""), "xvfb_started": xvfb is not None})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
