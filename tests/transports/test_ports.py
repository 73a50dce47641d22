"""Serial port discovery: classification and the table, from real pyserial ListPortInfo objects."""

from __future__ import annotations

import json
import os

import pytest
from serial.tools.list_ports_common import ListPortInfo

from bodypad.transports.ports import (
    NONE_FOUND,
    PortInfo,
    by_id_aliases,
    classify,
    format_ports,
    list_ports,
    port_from_info,
    sort_ports,
)


def usb_port(device: str, vid: int | None, pid: int | None, product: str | None = None,
             serial_number: str | None = None) -> ListPortInfo:
    """A ListPortInfo filled in the way pyserial's Linux backend fills one for a USB device."""
    info = ListPortInfo(device, skip_link_detection=True)
    info.vid, info.pid, info.product, info.serial_number = vid, pid, product, serial_number
    if vid is not None:
        info.manufacturer = "Maker"
        info.description = info.usb_description()
        info.hwid = info.usb_info()
    return info


@pytest.mark.parametrize(
    ("vid", "pid", "name"),
    [
        (0x10C4, 0xEA60, "CP210x"),
        (0x1A86, 0x7523, "CH340"),
        (0x1A86, 0x55D4, "CH9102"),
        (0x0403, 0x6001, "FTDI"),
        (0x0403, 0x6014, "FTDI"),
        (0x0403, 0x6015, "FTDI"),
        (0x2341, 0x0043, "Arduino"),
        (0x303A, 0x1001, "ESP32"),
        (0x2E8A, 0x000A, "RP2040"),
        (0x0483, 0x5740, "STM32"),
        (0x1915, 0x520F, "nRF"),
    ],
)
def test_known_chips_are_likely_receivers(vid, pid, name):
    likely, reason = classify(vid, pid)
    assert likely is True
    assert name in reason


def test_other_ports_are_not_likely():
    assert classify(None, None) == (False, "not a USB port (built-in or virtual)")
    likely, reason = classify(0x0403, 0x6010)  # an FTDI part not in the list
    assert likely is False and "0403:6010" in reason
    assert classify(0x046D, 0xC52B)[0] is False  # a mouse receiver


def test_port_from_real_list_port_info():
    port = port_from_info(usb_port("/dev/ttyUSB0", 0x10C4, 0xEA60, "CP2102 USB to UART", "0001"))
    assert port == PortInfo(
        device="/dev/ttyUSB0", description="CP2102 USB to UART", vid=0x10C4, pid=0xEA60,
        serial_number="0001", likely_receiver=True, reason="Silicon Labs CP210x USB-UART bridge",
    )
    assert port.url == "serial:///dev/ttyUSB0"
    assert port.usb_id == "10c4:ea60"
    assert json.loads(json.dumps(port.as_dict())) == {
        "device": "/dev/ttyUSB0", "description": "CP2102 USB to UART", "vid": 0x10C4, "pid": 0xEA60,
        "serial_number": "0001", "likely_receiver": True, "reason": "Silicon Labs CP210x USB-UART bridge",
        "by_id": None, "usb_id": "10c4:ea60", "url": "serial:///dev/ttyUSB0",
    }
    builtin = port_from_info(usb_port("/dev/ttyS0", None, None))
    assert builtin.description == "" and builtin.usb_id == "-" and not builtin.likely_receiver
    assert port_from_info(usb_port("COM3", 0x1A86, 0x7523)).url == "serial://COM3"


def test_stable_by_id_name_is_preferred(tmp_path):
    device = tmp_path / "ttyACM0"
    device.touch()
    (tmp_path / "by-id").mkdir()
    link = tmp_path / "by-id" / "usb-Espressif_USB_JTAG_serial_debug_unit_AA:BB-if00"
    link.symlink_to(device)
    aliases = by_id_aliases(str(tmp_path / "by-id"))
    assert aliases == {os.path.realpath(device): str(link)}
    port = port_from_info(usb_port(str(device), 0x303A, 0x1001), aliases)
    assert port.by_id == str(link) and port.url == f"serial://{link}"
    assert by_id_aliases(str(tmp_path / "absent")) == {}


def test_likely_receivers_first_then_natural_order():
    infos = [
        usb_port("/dev/ttyS0", None, None),
        usb_port("/dev/ttyUSB10", 0x1A86, 0x7523),
        usb_port("/dev/ttyACM0", 0x046D, 0xC52B),
        usb_port("/dev/ttyUSB2", 0x0403, 0x6001),
    ]
    order = [p.device for p in sort_ports(map(port_from_info, infos))]
    assert order == ["/dev/ttyUSB2", "/dev/ttyUSB10", "/dev/ttyACM0", "/dev/ttyS0"]


def test_table_shows_the_url_to_use():
    ports = sort_ports([
        port_from_info(usb_port("/dev/ttyS0", None, None)),
        port_from_info(usb_port("/dev/ttyUSB0", 0x10C4, 0xEA60, "CP2102 USB to UART", "0001")),
    ])
    text = format_ports(ports)
    lines = text.splitlines()
    assert "URL" in lines[0] and "USB ID" in lines[0]
    assert lines[1].startswith("*") and "serial:///dev/ttyUSB0" in lines[1] and "10c4:ea60" in lines[1]
    assert "CP210x" in lines[1] and "0001" in lines[1]
    assert "serial:///dev/ttyS0" in lines[2] and not lines[2].startswith("*")
    assert "bodypad run serial:///dev/ttyUSB0" in lines[-1]
    # Columns line up: every URL starts at the same offset.
    assert lines[1].index("serial://") == lines[2].index("serial://") == lines[0].index("URL")


def test_table_without_a_likely_receiver_says_so():
    text = format_ports([port_from_info(usb_port("/dev/ttyS0", None, None))])
    assert "serial:///dev/ttyS0" in text
    assert "no port looks like a receiver" in text.splitlines()[-1]


def test_no_ports_says_what_to_check():
    text = format_ports([])
    assert text == NONE_FOUND
    assert "no serial ports found" in text and "plugged in" in text and "driver" in text
    assert "\n" not in text


def test_list_ports_runs_on_this_machine():
    ports = list_ports()
    assert all(isinstance(p, PortInfo) for p in ports)
    assert ports == sort_ports(ports)
    assert isinstance(format_ports(ports), str)
