"""First-run checks: can bodypad send input here, and do the sensors talk properly?

`SensorChecks` watches the pipeline's status while a run goes on (`bodypad.cli.console`) and names
two setup problems, each as one line with the fix: a sensor that sends SAMPLE frames but never sent
HELLO (its samples cannot be scaled, see `bodypad.stages.fusion`; the firmware must send HELLO at
start-up and periodically, firmware/PROTOCOL.md), and a sensor of the body configuration that sent
nothing at all. `output_checks()` tries each output backend's own availability check
(`bodypad.outputs.load_backend`: /dev/uinput permission and the udev rule, the X display for pynput,
Wayland) and keeps its one-line message. ``bodypad doctor [SOURCE_URL]`` runs all of it without
running a profile.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: A sensor seen only through SAMPLE frames for this long (s) is reported as never having sent HELLO.
HELLO_AFTER_S = 3.0
#: A sensor of the body configuration not seen for this long after the start (s) is reported missing.
MISSING_AFTER_S = 5.0
#: How long `bodypad doctor SOURCE_URL` listens by default (s).
LISTEN_S = 6.0


def _label(row: dict[str, Any], expected: dict[int, str]) -> str:
    name = row.get("name") or expected.get(row["sensor_id"])
    return f"{name} (id {row['sensor_id']})" if name else f"id {row['sensor_id']}"


class SensorChecks:
    """Setup problems seen in successive `Pipeline.status()` snapshots; `update` returns those holding now.

    `expected` is sensor id -> segment name from the body configuration (empty: no missing check);
    `clock` gives seconds (wall time): a sensor's age counts from the first snapshot it appears in,
    the run's from construction.
    """

    def __init__(self, expected: dict[int, str], *, hello_after_s: float = HELLO_AFTER_S,
                 missing_after_s: float = MISSING_AFTER_S, clock: Callable[[], float] = time.monotonic) -> None:
        self.expected = dict(expected)
        self.hello_after_s = hello_after_s
        self.missing_after_s = missing_after_s
        self.clock = clock
        self.start_s = clock()
        self.first_seen_s: dict[int, float] = {}

    def update(self, status: dict[str, Any], now_s: float | None = None) -> list[str]:
        """The problems holding in `status` at wall time `now_s` (default: the clock), one line each."""
        now = self.clock() if now_s is None else now_s
        rows = status["sensors"]
        problems = []
        for row in rows:
            first = self.first_seen_s.setdefault(row["sensor_id"], now)
            if not row["configured"] and row["samples"] > 0 and now - first >= self.hello_after_s:
                problems.append(f"sensor {_label(row, self.expected)} sends samples but never sent HELLO "
                                f"({row['samples']} samples ignored): its firmware must send HELLO at start-up and "
                                "every few seconds (firmware/PROTOCOL.md); update or restart that sensor")
        if now - self.start_s >= self.missing_after_s:
            seen = {row["sensor_id"] for row in rows}
            waited = f"{self.missing_after_s:g} s"
            if not rows:
                problems.append(f"no frames from any sensor after {waited} on {status['source']}: check the "
                                "receiver is plugged in and the URL is right (`bodypad ports` lists receivers), "
                                "and that the sensors are powered")
            else:
                for sid, segment in sorted(self.expected.items()):
                    if sid not in seen:
                        problems.append(f"no frames from {segment} (id {sid}) after {waited}: check it is powered "
                                        "and paired")
        return problems


@dataclass(frozen=True)
class Check:
    """One line of the doctor's report: `what` was checked ("" when the message says it), `ok`, and what was
    found (with the fix when not ok)."""

    what: str
    ok: bool
    message: str


def platform_outputs() -> list[str]:
    """The output backends that can exist on this operating system."""
    if sys.platform.startswith("linux"):
        return ["log", "pynput", "uinput", "gamepad"]
    if sys.platform == "win32":
        return ["log", "pynput", "vgamepad"]
    return ["log", "pynput"]


def output_checks(names: list[str] | None = None) -> list[Check]:
    """Try each backend's availability check; the `BackendUnavailable` message is the fix."""
    from bodypad.errors import BodypadError
    from bodypad.outputs import backend_info, load_backend

    checks = []
    for name in names or platform_outputs():
        info = backend_info(name)
        try:
            load_backend(name)
        except BodypadError as exc:
            checks.append(Check(f"output {name}", False, str(exc)))
        else:
            checks.append(Check(f"output {name}", True, info.description))
    return checks


def port_check() -> Check:
    """Whether a likely receiver is plugged in (`bodypad.transports.ports`); never a failure by itself."""
    from bodypad.transports.ports import list_ports

    likely = [p for p in list_ports() if p.likely_receiver]
    if likely:
        return Check("receiver", True, "likely receiver(s): " + ", ".join(p.url for p in likely))
    return Check("receiver", True, "no USB serial receiver plugged in (fine for sim:// and udp:// sources; "
                 "`bodypad ports` lists every port)")


def source_checks(url: str, listen_s: float, expected: dict[int, str]) -> list[Check]:
    """Listen to `url` for `listen_s` seconds; one check per sensor seen, plus every setup problem."""
    from bodypad.pipeline import Pipeline
    from bodypad.transports import open_source

    wait = max(listen_s - 1.0, 0.5)
    checks = SensorChecks(expected, hello_after_s=min(HELLO_AFTER_S, wait), missing_after_s=min(MISSING_AFTER_S, wait))

    def watch(status: dict[str, Any]) -> None:
        checks.update(status)  # notes when each sensor first appears

    pipeline = Pipeline(open_source(url), on_status=watch, status_interval_s=0.25)
    summary = pipeline.run(duration_s=listen_s).as_dict()
    problems = checks.update(summary)
    out = []
    for row in summary["sensors"]:
        if not row["configured"]:
            continue
        battery = f", battery {row['battery_pct']}%" if row["battery_pct"] is not None else ""
        lost = f", lost {row['lost']}" if row["lost"] else ""
        out.append(Check(f"sensor {_label(row, expected)}", True,
                         f"{row['rate_hz']:.0f} Hz, {row['imu']}"
                         f"{battery}{lost}"))
    out += [Check("", False, p) for p in problems]
    if summary["framer"]["crc_errors"]:
        out.append(Check("link", False, f"{summary['framer']['crc_errors']} frames failed their CRC: move the "
                         "receiver closer or away from USB 3 ports and Wi-Fi routers"))
    return out


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``doctor`` on an argparse subparsers object; the handler is `cmd_doctor`."""
    p = subparsers.add_parser("doctor", help="check this machine and the sensors before playing", description=(
        "Check that bodypad can send input here (each output: /dev/uinput permission, X display, Wayland) and, "
        "given SOURCE_URL, listen to it and check every sensor sent HELLO and every sensor of the body "
        "configuration is heard. Exit 0 when all is well, 1 when a check found a problem."))
    p.add_argument("source", metavar="SOURCE_URL", nargs="?", help="also listen to this source, e.g. serial:///dev/ttyUSB0")
    p.add_argument("--output", metavar="NAME", help="check only this output (default: every output of this system)")
    p.add_argument("--listen", metavar="SECONDS", type=float, default=LISTEN_S,
                   help=f"how long to listen to SOURCE_URL (default {LISTEN_S:g})")
    p.add_argument("--body", metavar="FILE", help="body configuration: which sensor ids to expect (default: ten)")
    p.set_defaults(func=cmd_doctor)
    return p


def cmd_doctor(args: argparse.Namespace) -> int:
    """Print one line per check; exit code 0 when every check passed, 1 otherwise."""
    from bodypad.errors import UsageError
    from bodypad.files.body_config import load_body_config

    if not args.listen > 0:
        raise UsageError(f"--listen takes seconds above 0, not {args.listen:g}")
    checks = output_checks([args.output] if args.output else None)
    checks.append(port_check())
    if args.source:
        body = load_body_config(args.body)
        checks += source_checks(args.source, args.listen, body.segment_by_sensor)
    for check in checks:
        print(f"{'ok' if check.ok else 'PROBLEM':<8} {check.what + ': ' if check.what else ''}{check.message}")
    bad = sum(not c.ok for c in checks)
    print(f"{len(checks) - bad} ok, {bad} problem{'s' if bad != 1 else ''}")
    return 0 if bad == 0 else 1
