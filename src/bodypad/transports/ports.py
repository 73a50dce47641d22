"""Serial port discovery for `bodypad ports`: which ports exist, and which look like a receiver.

Ports come from pyserial's `serial.tools.list_ports`. A port is a *likely receiver* when its USB
vendor:product id belongs to a USB-serial bridge or a microcontroller with native USB that
receiver boards are built on (`KNOWN_CHIPS`); ids from the vendors' published USB ids and the
linux-usb.org id list. On Linux each port also gets its ``/dev/serial/by-id/...`` name when udev
made one: that name stays the same when the receiver moves to another USB socket, so it is the
URL `format_ports` suggests.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import dataclass

from serial.tools import list_ports as serial_list_ports
from serial.tools.list_ports_common import ListPortInfo

#: (USB vendor id, product id or None for every product of that vendor) -> chip or board family.
KNOWN_CHIPS: dict[tuple[int, int | None], str] = {
    (0x10C4, 0xEA60): "Silicon Labs CP210x USB-UART bridge",
    (0x1A86, 0x7523): "WCH CH340 USB-UART bridge",
    (0x1A86, 0x55D4): "WCH CH9102 USB-UART bridge",
    (0x0403, 0x6001): "FTDI FT232R USB-UART bridge",
    (0x0403, 0x6014): "FTDI FT232H USB-UART bridge",
    (0x0403, 0x6015): "FTDI FT231X USB-UART bridge",
    (0x2341, None): "Arduino board",
    (0x303A, None): "Espressif ESP32 native USB",
    (0x2E8A, None): "Raspberry Pi RP2040 native USB",
    (0x0483, 0x5740): "STM32 virtual COM port",
    (0x1915, None): "Nordic nRF native USB",
}

BY_ID_DIR = "/dev/serial/by-id"


@dataclass(frozen=True, slots=True)
class PortInfo:
    """One serial port. `vid`/`pid` are USB ids (None for built-in or virtual ports).

    `by_id` is a stable alias of `device` (Linux ``/dev/serial/by-id``) or None; `reason` says why
    the port is or is not a likely receiver.
    """

    device: str
    description: str
    vid: int | None
    pid: int | None
    serial_number: str | None
    likely_receiver: bool
    reason: str
    by_id: str | None = None

    @property
    def usb_id(self) -> str:
        """``vvvv:pppp`` in hex, or ``-`` for a port that is not on USB."""
        if self.vid is None or self.pid is None:
            return "-"
        return f"{self.vid:04x}:{self.pid:04x}"

    @property
    def url(self) -> str:
        """The source URL to give `bodypad run`, preferring the stable by-id name."""
        return "serial://" + (self.by_id or self.device)

    def as_dict(self) -> dict[str, object]:
        """Every field plus `url` and `usb_id`, for ``bodypad ports --json``."""
        return {
            "device": self.device, "description": self.description, "vid": self.vid, "pid": self.pid,
            "serial_number": self.serial_number, "likely_receiver": self.likely_receiver,
            "reason": self.reason, "by_id": self.by_id, "usb_id": self.usb_id, "url": self.url,
        }


def classify(vid: int | None, pid: int | None) -> tuple[bool, str]:
    """(likely receiver, reason) from USB vendor and product id."""
    if vid is None or pid is None:
        return False, "not a USB port (built-in or virtual)"
    name = KNOWN_CHIPS.get((vid, pid)) or KNOWN_CHIPS.get((vid, None))
    if name is not None:
        return True, name
    return False, f"USB device {vid:04x}:{pid:04x} is not a known USB-serial chip"


def by_id_aliases(by_id_dir: str = BY_ID_DIR) -> dict[str, str]:
    """Resolved device path -> its alias in `by_id_dir` (first in name order); {} when absent."""
    try:
        names = sorted(os.listdir(by_id_dir))
    except OSError:
        return {}
    aliases: dict[str, str] = {}
    for name in names:
        link = os.path.join(by_id_dir, name)
        aliases.setdefault(os.path.realpath(link), link)
    return aliases


def port_from_info(info: ListPortInfo, aliases: dict[str, str] | None = None) -> PortInfo:
    """A `PortInfo` from one pyserial `ListPortInfo`; `aliases` as from `by_id_aliases`."""
    likely, reason = classify(info.vid, info.pid)
    description = info.description if info.description and info.description != "n/a" else ""
    if not description:
        description = " ".join(filter(None, (info.manufacturer, info.product)))
    by_id = (aliases or {}).get(os.path.realpath(info.device)) if info.device else None
    return PortInfo(
        device=info.device, description=description, vid=info.vid, pid=info.pid,
        serial_number=info.serial_number, likely_receiver=likely, reason=reason, by_id=by_id,
    )


def _natural_key(text: str) -> list[object]:
    """``ttyUSB2`` before ``ttyUSB10``."""
    return [int(part) if part.isdigit() else part.lower() for part in re.split(r"(\d+)", text)]


def sort_ports(ports: Iterable[PortInfo]) -> list[PortInfo]:
    """Likely receivers first, then by device name in natural order."""
    return sorted(ports, key=lambda p: (not p.likely_receiver, _natural_key(p.device)))


def list_ports() -> list[PortInfo]:
    """The serial ports of this machine, likely receivers first."""
    aliases = by_id_aliases()
    return sort_ports(port_from_info(info, aliases) for info in serial_list_ports.comports())


NONE_FOUND = (
    "no serial ports found. Check that the receiver is plugged in and powered (try another cable: "
    "some USB cables only charge), that the system sees it (Linux: `dmesg | tail` right after plugging "
    "in; Windows: Device Manager > Ports), and that its USB-serial driver is installed (CP210x, CH340)."
)


def format_ports(ports: list[PortInfo]) -> str:
    """A human table: URL to use, USB id, what the chip is, description, serial number."""
    if not ports:
        return NONE_FOUND
    header = ("", "URL", "USB ID", "CHIP / WHY", "DESCRIPTION", "SERIAL")
    rows = [
        ("*" if p.likely_receiver else " ", p.url, p.usb_id, p.reason, p.description or "-",
         p.serial_number or "-")
        for p in ports
    ]
    widths = [max(len(row[i]) for row in (header, *rows)) for i in range(len(header))]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
             for row in (header, *rows)]
    likely = sum(p.likely_receiver for p in ports)
    if likely:
        first = next(p.url for p in ports if p.likely_receiver)
        lines.append(f"* = likely receiver ({likely}); run it with: bodypad run {first}")
    else:
        lines.append(
            "no port looks like a receiver (no known USB-serial chip): plug the receiver in, "
            "or use one of the URLs above if your board uses another chip."
        )
    return "\n".join(lines)
