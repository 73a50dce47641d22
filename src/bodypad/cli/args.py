"""Argument types and flags shared by the subcommands; argparse with one-line errors."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import NoReturn


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors that point at --help."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def duration(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--duration takes seconds, e.g. 10 or 2.5, not {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"--duration must be more than 0 seconds, not {text!r}")
    return value


def filter_name(text: str) -> str:
    from bodypad.core.fusion import filter_names

    names = filter_names()
    if text not in names:
        raise argparse.ArgumentTypeError(f"unknown filter {text!r}: choose one of {', '.join(names)}")
    return text


def port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--port takes a TCP port number (0-65535), not {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"--port must be within 0-65535, not {value}")
    return value


def add_body_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--body", metavar="FILE", type=Path,
                        help="body configuration: height, sensor to segment, mounts (docs/calibration.md)")
    parser.add_argument("--calibration", metavar="FILE", type=Path,
                        help="calibration from `bodypad calibrate`; without it the run starts by calibrating")
    parser.add_argument("--correction", metavar="MODEL", type=Path,
                        help="learned joint correction from `bodypad train-correction`, applied to every pose "
                        "(docs/analysis.md)")


def add_viewer_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--viewer", action="store_true", help="serve the live skeleton page on 127.0.0.1")
    parser.add_argument("--port", type=port, default=8765, metavar="N", help="viewer port (0 picks a free one)")
