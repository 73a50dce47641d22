"""The `bodypad` command line (contract in DESIGN.md, "The command line"): the parser, and errors to exit codes.

One module per command or group: `run` (run, view, demo, record, features, validate, ports), `calibrate`,
`doctor`, `analysis` (export, plot, compare, train-correction, learn-gesture); `console` is the live panel.

Every user error ends in one line on stderr and a non-zero exit code, never a traceback:
`BodypadError` subclasses carry the message and the code; argparse mistakes exit 2.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import traceback
from collections.abc import Sequence

from bodypad import __version__
from bodypad.cli.args import Parser
from bodypad.errors import BodypadError

log = logging.getLogger("bodypad")

EXIT_OK = 0
EXIT_INTERNAL = 70


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="bodypad",
        description="Body-worn IMU sensors as a game controller. Sources are URLs: serial:///dev/ttyUSB0, "
        "udp://127.0.0.1:7770, replay://session.bpr, sim://still.",
    )
    parser.add_argument("--version", action="version", version=f"bodypad {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging (and tracebacks on crashes)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    from bodypad.cli import analysis as analysis_commands
    from bodypad.cli import calibrate as calibrate_command
    from bodypad.cli import doctor
    from bodypad.cli import run as run_commands

    run_commands.add_parsers(sub)
    calibrate_command.add_parser(sub)
    doctor.add_parser(sub)
    analysis_commands.add_parsers(sub)
    run_commands.add_ports_parser(sub)
    return parser


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush does not raise again on a closed pipe."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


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
    except BrokenPipeError:  # `bodypad ... | head`: the reader went away; stop quietly like other tools
        _silence_stdout()
        return 141
    except Exception as exc:  # a bug, not a user mistake: short by default, full with -v
        if args.verbose:
            traceback.print_exc()
        print(f"bodypad {args.command}: internal error: {type(exc).__name__}: {exc} "
              "(run again with -v for the traceback and report it)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    raise SystemExit(main())
