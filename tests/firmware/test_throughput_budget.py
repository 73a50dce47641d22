"""firmware/tools/throughput_budget.py against hand arithmetic, and firmware/README.md against the script."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from bodypad.protocol import Hello, Sample, Status, encode_packet

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "firmware" / "tools" / "throughput_budget.py"
README = ROOT / "firmware" / "README.md"
BEGIN, END = "<!-- throughput-budget:begin -->", "<!-- throughput-budget:end -->"


@pytest.fixture(scope="module")
def tb():
    spec = importlib.util.spec_from_file_location("throughput_budget", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["throughput_budget"] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


def test_frame_sizes_are_what_the_python_encoder_writes(tb):
    hello = Hello(1, 1, 16, 2000, 0, 100, (1, 0, 0), 0)
    sample = Sample(1, 0, 0, (0, 0, 0), (0, 0, 0))
    sample_mag = Sample(1, 0, 0, (0, 0, 0), (0, 0, 0), (0, 0, 0))
    status = Status(1, 0, 255, 127, 0, 0)
    packets = {"HELLO": hello, "SAMPLE": sample, "SAMPLE_MAG": sample_mag, "STATUS": status}
    for name, packet in packets.items():
        assert tb.wire_bytes(name) == len(encode_packet(packet)) <= 32


def test_packet_timing_by_hand(tb):
    # A SAMPLE: 1 preamble + 5 address + 25 payload + 2 CRC bytes, plus the 9-bit control field.
    assert tb.air_bits(25) == (1 + 5 + 25 + 2) * 8 + 9 == 273
    assert tb.time_on_air_us(25) == pytest.approx(273 / 2.0)  # 2 bits per us at 2 Mbps
    assert tb.time_on_air_us(0) == pytest.approx(73 / 2.0)  # the ACK: no payload
    assert tb.channel_busy_us(25) == pytest.approx(136.5 + 130 + 36.5)
    # T_ESB = upload 25 bytes at 4 MHz (50 us) + 2 x 130 us settling + air + ACK + 6 us IRQ.
    assert tb.t_esb_us(25) == pytest.approx(50 + 260 + 136.5 + 36.5 + 6)
    assert tb.air_bits(31) == 321 and tb.air_bits(tb.wire_bytes("SAMPLE_MAG")) == 321


def test_default_setup_by_hand(tb):
    default = next(s for s in tb.SCENARIOS if s.name.startswith("bodypad default"))
    assert (default.radios, default.sensors_per_radio, default.rate_hz) == (2, 5, 100)
    b = tb.budget(default)
    per_sensor_bytes = 100 * 25 + 0.5 * 23 + 1 * 21  # samples, HELLO every 2 s, STATUS every s
    assert b["payload_bps_per_radio"] == pytest.approx(5 * per_sensor_bytes * 8)
    assert b["payload_share_of_air"] == pytest.approx(5 * per_sensor_bytes * 8 / 2e6)
    assert b["serial_bps"] == pytest.approx(10 * per_sensor_bytes * 10)  # 8N1: 10 bits a byte
    assert b["serial_share_921600"] == pytest.approx(10 * per_sensor_bytes * 10 / 921600)
    u = (100 * 303 + 0.5 * 295 + 1 * 287) / 1e6  # one sensor's channel share, first tries
    assert tb.collision_free(u, 5) == pytest.approx((1 - 2 * u) ** 4)
    # Retries only add load: the fixed point is below the first-try figure, and consistent.
    assert b["p_collision_free"] < (1 - 2 * u) ** 4
    q = 1 - b["p_collision_free"]
    assert b["attempts_per_packet"] == pytest.approx(1 + q + q * q)
    fixed_point = tb.collision_free(u * b["attempts_per_packet"], 5)
    assert b["p_collision_free"] == pytest.approx(fixed_point, abs=1e-9)
    assert b["p_lost"] == pytest.approx(q ** 3)
    assert b["channel_busy_share"] == pytest.approx(5 * u * b["attempts_per_packet"])


def test_more_senders_per_radio_only_make_it_worse(tb):
    lone = tb.budget(tb.Scenario("x", 1, 1, 200))
    assert lone["p_collision_free"] == 1.0 and lone["p_lost"] == 0.0 and lone["attempts_per_packet"] == 1.0
    losses = [tb.budget(tb.Scenario("x", 1, n, 100))["p_lost"] for n in range(1, 11)]
    assert losses == sorted(losses)
    # The paper's finding in the model: ten senders on one radio lose far more than two groups of five.
    ten = tb.budget(tb.Scenario("x", 1, 10, 100))
    two_fives = tb.budget(tb.Scenario("x", 2, 5, 100))
    assert ten["p_lost"] > 10 * two_fives["p_lost"]


def test_readme_table_is_the_script_output(tb):
    text = README.read_text()
    assert BEGIN in text and END in text
    block = text.split(BEGIN, 1)[1].split(END, 1)[0]
    assert block.strip("\n") == tb.markdown_tables().strip("\n")


def test_script_prints_the_tables(tb):
    out = subprocess.run([sys.executable, str(SCRIPT)], capture_output=True, text=True, check=True,
                         timeout=60)
    assert out.stdout == tb.markdown_tables()
