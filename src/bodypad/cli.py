"""The `bodypad` command line (contract in DESIGN.md, "The command line").

Every user error ends in one line on stderr and a non-zero exit code, never a traceback:
`BodypadError` subclasses carry the message and the code; argparse mistakes exit 2.
"""

from __future__ import annotations

import argparse
import json
import logging
import signal
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from bodypad import __version__
from bodypad.errors import BodypadError, UsageError

log = logging.getLogger("bodypad")

EXIT_OK = 0
EXIT_INTERNAL = 70


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors that point at --help."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def _duration(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--duration takes seconds, e.g. 10 or 2.5, not {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"--duration must be more than 0 seconds, not {text!r}")
    return value


def _filter_name(text: str) -> str:
    from bodypad.core.fusion import filter_names

    names = filter_names()
    if text not in names:
        raise argparse.ArgumentTypeError(f"unknown filter {text!r}: choose one of {', '.join(names)}")
    return text


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bodypad",
        description="Body-worn IMU sensors as a game controller. Sources are URLs: serial:///dev/ttyUSB0, "
        "udp://127.0.0.1:7770, replay://session.bpr, sim://still.",
    )
    parser.add_argument("--version", action="version", version=f"bodypad {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging (and tracebacks on crashes)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    run = sub.add_parser("run", help="run the pipeline on a source", description=(
        "Read sensors from SOURCE_URL and run the pipeline, printing a status line every second."))
    run.add_argument("source", metavar="SOURCE_URL", help="e.g. sim://still, serial:///dev/ttyUSB0, replay://s.bpr")
    run.add_argument("--duration", type=_duration, metavar="SECONDS", help="stop cleanly after this long")
    run.add_argument("--fusion", metavar="FILTER", default="vqf", type=_filter_name,
                     help="orientation filter: vqf (default), paper-ekf, paper-alg2")
    run.add_argument("--record", metavar="FILE", type=Path, help="also record the session to FILE (.bpr)")
    run.add_argument("--summary", metavar="FILE", type=Path, help="write the end-of-run summary as JSON to FILE")
    run.add_argument("--quiet", action="store_true", help="no status lines, only the end-of-run summary")
    run.set_defaults(func=cmd_run)

    rec = sub.add_parser("record", help="record a source to a session file", description=(
        "Record raw frames with host receive times to FILE; replay it with replay://FILE."))
    rec.add_argument("source", metavar="SOURCE_URL")
    rec.add_argument("-o", "--output", metavar="FILE", type=Path, required=True, help="session file to write (.bpr)")
    rec.add_argument("--duration", type=_duration, metavar="SECONDS", help="stop cleanly after this long")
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

    ports = sub.add_parser("ports", help="list serial ports that may be bodypad receivers")
    ports.add_argument("--json", action="store_true", help="machine-readable output")
    ports.set_defaults(func=cmd_ports)
    return parser


def _run_pipeline(args: argparse.Namespace, recorder_path: Path | None, overwrite: bool = False) -> int:
    from bodypad.pipeline import Pipeline
    from bodypad.status_format import status_line, summary_lines
    from bodypad.transports import open_source

    source = open_source(args.source)
    recorder = None
    if recorder_path is not None and recorder_path.exists() and not overwrite:
        hint = "pass --overwrite to replace it" if args.command == "record" else "delete it first"
        raise UsageError(f"{recorder_path} already exists: choose another file name, or {hint}")
    if recorder_path is not None:
        from bodypad.recording import SessionWriter

        metadata = {"source_url": args.source, "sensor_names": getattr(source, "sensor_names", {}),
                    "command": sys.argv[1:]}
        recorder = SessionWriter(recorder_path, metadata, overwrite=overwrite)

    def show(status: dict[str, Any]) -> None:
        print(status_line(status), file=sys.stderr, flush=True)

    stages = []
    if getattr(args, "fusion", None):
        from bodypad.stages.fusion import FusionStage

        stages.append(FusionStage(args.fusion))
    pipeline = Pipeline(source, stages, recorder=recorder, on_status=None if args.quiet else show)
    with _stop_on_signals(pipeline.stop):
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


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING,
                        format="bodypad: %(levelname)s: %(message)s")
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except BodypadError as exc:
        print(f"bodypad {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # a bug, not a user mistake: short by default, full with -v
        if args.verbose:
            traceback.print_exc()
        print(f"bodypad {args.command}: internal error: {type(exc).__name__}: {exc} "
              "(run again with -v for the traceback and report it)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    raise SystemExit(main())
