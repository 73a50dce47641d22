"""The commands that run the pipeline on a source (``run``, ``view``, ``demo``, ``record``) and the small
ones beside them (``features``, ``validate``, ``ports``); each ``cmd_*`` takes the parsed arguments and
returns an exit code."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bodypad.cli.args import add_body_flags, add_viewer_flags, duration, filter_name, port
from bodypad.errors import UsageError

EXIT_OK = 0


def add_parsers(sub: Any) -> None:
    """Register this module's commands on an argparse subparsers object."""
    run = sub.add_parser("run", help="run the pipeline on a source", description=(
        "Read sensors from SOURCE_URL and run the pipeline. On a terminal a live status panel (sensors, rules, "
        "held inputs, latency) with keys r recenter, p pause/resume the rules, q quit; otherwise a status line "
        "every second on stderr. Before playing, `bodypad doctor` checks outputs and sensors."))
    run.add_argument("source", metavar="SOURCE_URL", help="e.g. sim://still, serial:///dev/ttyUSB0, replay://s.bpr")
    run.add_argument("--duration", type=duration, metavar="SECONDS", help="stop cleanly after this long")
    run.add_argument("--fusion", metavar="FILTER", default="vqf", type=filter_name,
                     help="orientation filter: vqf (default), paper-ekf, paper-alg2")
    run.add_argument("--record", metavar="FILE", type=Path, help="also record the session to FILE (.bpr)")
    run.add_argument("--summary", metavar="FILE", type=Path, help="write the end-of-run summary as JSON to FILE")
    run.add_argument("--quiet", action="store_true", help="no status lines, only the end-of-run summary")
    run.add_argument("--profile", metavar="FILE",
                     help="run the profile's rules on the features (fps, flight, powerpoint or a .yaml path); "
                     "hot-reloaded when the file changes")
    run.add_argument("--output", metavar="NAME",
                     help="where the rules' events go: log (default), record, pynput, uinput, gamepad, vgamepad")
    add_body_flags(run)
    add_viewer_flags(run)
    run.set_defaults(func=cmd_run)

    view = sub.add_parser("view", help="show a source live in the browser (sends no input)", description=(
        "Read sensors from SOURCE_URL, pose the skeleton and serve the live page on 127.0.0.1."))
    view.add_argument("source", metavar="SOURCE_URL")
    view.add_argument("--port", type=port, default=8765, metavar="N", help="viewer port (0 picks a free one)")
    view.add_argument("--duration", type=duration, metavar="SECONDS", help="stop cleanly after this long")
    view.add_argument("--fusion", metavar="FILTER", default="vqf", type=filter_name,
                      help="orientation filter: vqf (default), paper-ekf, paper-alg2")
    view.add_argument("--summary", metavar="FILE", type=Path, help="write the end-of-run summary as JSON to FILE")
    view.add_argument("--quiet", action="store_true", help="no status lines, only the end-of-run summary")
    add_body_flags(view)
    view.set_defaults(func=cmd_view, viewer=True)

    demo = sub.add_parser("demo", help="the simulator through a shipped profile, events printed as JSON lines",
                          description="Play the simulator's demo scenario for a shipped profile through the whole "
                          "pipeline (features, rules) with the log output: nothing is sent to the desktop.")
    demo.add_argument("which", nargs="?", default="fps", choices=sorted(DEMOS),
                      help="fps (default), flight or slides")
    demo.add_argument("--speed", metavar="X", default="1",
                      help="times real time, or max for as fast as possible (default 1)")
    demo.add_argument("--duration", type=duration, metavar="SECONDS", help="stop cleanly after this long")
    demo.add_argument("--quiet", action="store_true", help="no status lines, only the end-of-run summary")
    demo.add_argument("--no-viewer", dest="viewer", action="store_false", help="do not serve the live page")
    demo.add_argument("--port", type=port, default=8765, metavar="N", help="viewer port (0 picks a free one)")
    demo.set_defaults(func=cmd_demo, viewer=True)

    feats = sub.add_parser("features", help="list the posture features a profile can use",
                           description="The feature catalogue: name, kind (number, bool, event), unit, meaning.")
    feats.add_argument("--json", action="store_true", help="machine-readable output")
    feats.set_defaults(func=cmd_features)

    rec = sub.add_parser("record", help="record a source to a session file", description=(
        "Record raw frames with host receive times to FILE; replay it with replay://FILE."))
    rec.add_argument("source", metavar="SOURCE_URL")
    rec.add_argument("-o", "--output", metavar="FILE", type=Path, required=True, help="session file to write (.bpr)")
    rec.add_argument("--duration", type=duration, metavar="SECONDS", help="stop cleanly after this long")
    rec.add_argument("--overwrite", action="store_true", help="replace FILE if it exists")
    rec.add_argument("--summary", metavar="FILE", type=Path, help="write the end-of-run summary as JSON to FILE")
    rec.add_argument("--quiet", action="store_true", help="no status lines, only the end-of-run summary")
    rec.set_defaults(func=cmd_record)

    val = sub.add_parser("validate", help="check profiles against the schema", description=(
        "Validate profile files; exit 0 when all are valid, 1 otherwise. Errors name the file, the line, "
        "the path inside it, what was expected and what was found."))
    val.add_argument("profiles", metavar="PROFILE", nargs="+", type=Path)
    val.add_argument("--quiet", action="store_true", help="print only errors")
    val.set_defaults(func=cmd_validate)



def add_ports_parser(sub: Any) -> None:
    """Register ``ports`` (listed last in ``bodypad --help``)."""
    ports = sub.add_parser("ports", help="list serial ports that may be bodypad receivers")
    ports.add_argument("--json", action="store_true", help="machine-readable output")
    ports.set_defaults(func=cmd_ports)


def _run_pipeline(args: argparse.Namespace, recorder_path: Path | None, overwrite: bool = False) -> int:
    from bodypad.cli.console import RunConsole
    from bodypad.cli.status_format import summary_lines
    from bodypad.pipeline import Pipeline
    from bodypad.transports import open_source

    source = open_source(args.source)
    recorder = None
    if recorder_path is not None and recorder_path.exists() and not overwrite:
        hint = "pass --overwrite to replace it" if args.command == "record" else "delete it first"
        raise UsageError(f"{recorder_path} already exists: choose another file name, or {hint}")
    if recorder_path is not None:
        from bodypad.files.session import SessionWriter

        metadata = {"source_url": args.source, "sensor_names": getattr(source, "sensor_names", {}),
                    "command": sys.argv[1:]}
        recorder = SessionWriter(recorder_path, metadata, overwrite=overwrite)

    from bodypad.stages import Run, build_run

    run = Run()
    profile = getattr(args, "profile", None) if args.command in ("run", "demo") else None
    if profile is not None:
        run = build_run(source, profile, getattr(args, "output", None), fusion=args.fusion,
                        truth_skeleton=getattr(args, "truth_skeleton", False),
                        body=getattr(args, "body", None), calibration=getattr(args, "calibration", None),
                        correction=getattr(args, "correction", None),
                        on_report=lambda line: print(f"bodypad: {line}", file=sys.stderr, flush=True))
    elif args.command == "run" and args.output is not None:
        raise UsageError("--output needs --profile: the profile's rules make the events the output sends")
    elif getattr(args, "fusion", None):
        with_skeleton = getattr(args, "viewer", False) or getattr(args, "body", None) is not None \
            or getattr(args, "correction", None) is not None
        run = build_run(fusion=args.fusion, body=getattr(args, "body", None),
                        calibration=getattr(args, "calibration", None),
                        with_skeleton=with_skeleton or getattr(args, "calibration", None) is not None,
                        correction=getattr(args, "correction", None))
    expected = run.skeleton.body.segment_by_sensor if run.skeleton is not None else None
    console = RunConsole(run, expected=expected, quiet=args.quiet)  # status panel or lines, keys r/p/q
    pipeline = Pipeline(source, run.stages(), recorder=recorder, on_status=console.on_status,
                        status_interval_s=console.interval_s, split_front=True)
    if getattr(args, "viewer", False):
        from bodypad.viewer import ViewerFeed, ViewerServer

        server = ViewerServer(port=args.port).start()
        pipeline.add_shutdown_hook(server.close)
        pipeline.add_observer(ViewerFeed(server, run=run).attach(pipeline))
        print(f"bodypad: viewer on {server.url}", file=sys.stderr, flush=True)
    pipeline.add_observer(console)
    if run.rules is not None and getattr(args, "command", None) == "run":
        from bodypad.cli.hotkeys import DesktopHotkeys

        hotkeys = DesktopHotkeys(run.rules, pipeline.request)
        problem = hotkeys.start()
        if problem is not None:
            print(f"bodypad: {problem}", file=sys.stderr, flush=True)
        pipeline.add_shutdown_hook(hotkeys.stop)
    with _stop_on_signals(pipeline.stop), console.running(pipeline):
        summary = pipeline.run(duration_s=args.duration).as_dict()
    for line in summary_lines(summary):
        print(line, file=sys.stderr)
    if args.summary is not None:
        try:
            args.summary.write_text(json.dumps(summary, indent=1) + "\n")
        except OSError as exc:
            raise UsageError(
                f"cannot write the summary to {args.summary}: {exc.strerror}; choose another path") from None
    return EXIT_OK


def cmd_run(args: argparse.Namespace) -> int:
    return _run_pipeline(args, args.record)


#: `bodypad demo NAME` -> (simulator scenario, shipped profile).
DEMOS = {"fps": ("fps-demo", "fps"), "flight": ("flight-demo", "flight"), "slides": ("slides-demo", "powerpoint")}

#: Seconds of standing still a demo plays after its scenario's last scripted step.
DEMO_TAIL_S = 2.0

def cmd_demo(args: argparse.Namespace) -> int:
    scenario, profile = DEMOS[args.which]
    speed = args.speed
    if speed != "max":
        try:
            if not float(speed) > 0:
                raise ValueError
        except ValueError:
            raise UsageError(f"--speed takes a positive number or max, not {speed!r}") from None
    from bodypad.sim.scenario import read_scenario

    scripted_s = read_scenario(scenario).scripted_s
    args.source = f"sim://{scenario}?speed={speed}&duration_s={scripted_s + DEMO_TAIL_S:g}"
    args.profile, args.output, args.fusion = profile, "log", "vqf"
    # The demo scenarios begin with the calibration routine (N-pose, T-pose, a few steps): the skeleton
    # stage calibrates from it, as it would on a person putting the sensors on.
    args.body = args.calibration = None
    args.record = None
    args.summary = None
    print(f"bodypad demo {args.which}: a simulated player ({scenario}: calibration poses, then the moves) through "
          f"the {profile} profile; the events are printed as JSON lines, nothing is sent to the desktop"
          + (" (open the viewer URL below to watch the skeleton)" if args.viewer else ""), file=sys.stderr, flush=True)
    return _run_pipeline(args, None)


def cmd_view(args: argparse.Namespace) -> int:
    return _run_pipeline(args, None)


def cmd_features(args: argparse.Namespace) -> int:
    from bodypad.core.feature_catalog import FEATURES, catalog_lines

    if args.json:
        print(json.dumps([{"name": s.name, "kind": s.kind, "unit": s.unit, "description": s.description,
                           "relative": s.relative, "limits": list(s.limits) if s.limits else None}
                          for s in FEATURES.values()]))
    else:
        try:
            for line in catalog_lines():
                print(line)
        except BrokenPipeError:  # `bodypad features | head`: the reader has what it wanted
            sys.stderr.close()
    return EXIT_OK


def cmd_record(args: argparse.Namespace) -> int:
    return _run_pipeline(args, args.output, overwrite=args.overwrite)


def cmd_validate(args: argparse.Namespace) -> int:
    from bodypad.rules import validate_files

    ok, lines = validate_files([str(p) for p in args.profiles])
    for line in lines:
        if args.quiet and (": valid" in line or line.lstrip().startswith("warning:")):
            continue
        print(line, file=sys.stdout if ok else sys.stderr)
    return EXIT_OK if ok else 1


def cmd_ports(args: argparse.Namespace) -> int:
    from bodypad.transports.ports import format_ports, list_ports

    found = list_ports()
    if args.json:
        print(json.dumps([p.as_dict() for p in found]))
    else:
        print(format_ports(found))
    return EXIT_OK


class _stop_on_signals:
    """SIGTERM and the first Ctrl-C ask the pipeline to stop cleanly; a second Ctrl-C forces it."""

    def __init__(self, stop: Callable[[str], None]) -> None:
        self._stop = stop
        self._previous: dict[int, Any] = {}
        self._interrupted = False

    def _handle(self, signum: int, frame: object) -> None:
        if signum == signal.SIGINT:
            if self._interrupted:
                raise KeyboardInterrupt
            self._interrupted = True
            self._stop("interrupted")
        else:
            self._stop("terminated")

    def __enter__(self) -> _stop_on_signals:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
