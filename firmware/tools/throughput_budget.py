"""Throughput budget of bodypad's radio link: sensors x rate x bytes against the nRF24L01+ and serial.

Run it to print the tables that firmware/README.md carries (a test checks they match):

    python firmware/tools/throughput_budget.py

Standard library only, importable (`budget`, `frame_timing`, `markdown_tables`).

Model (nRF24L01+ Product Specification v1.0, Nordic Semiconductor, 2008):

- An Enhanced ShockBurst packet on air is preamble (1 byte) + address (3-5 bytes, bodypad uses 5)
  + packet control field (9 bits: 6-bit payload length, 2-bit PID, NO_ACK flag) + payload (0-32
  bytes) + CRC (1-2 bytes, bodypad uses 2), section 7.3 "Enhanced ShockBurst packet format". At
  2 Mbps: t_on_air = (8 * (1 + address + payload + crc) + 9) / 2 Mbit/s.
- The acknowledgement is the same packet without payload. The receiver needs Tstby2a = 130 us to
  turn from RX to TX before sending it, and the sender as long to turn to RX (Tstby2a, "Operational
  timing"). The channel is taken for t_on_air + 130 us + t_ack per packet.
- On the sender, one packet costs T_ESB = T_UL + 2 * Tstby2a + t_on_air + t_ack + T_IRQ
  ("Enhanced ShockBurst timing"): T_UL = 8 * payload / SPI clock is the upload over SPI (4 MHz: the
  ATmega328P at 8 MHz runs SPI at F_CPU / 2), T_IRQ = 6.0 us at 2 Mbps.
- Enhanced ShockBurst has no carrier sense: senders of one group transmit when their IMU says so.
  For periodic senders with unsynchronised clocks a packet survives when no other sender's packet
  starts within one channel-busy time either side of it, so
  P(no collision) = (1 - 2 * u) ** (senders - 1), u = one sender's share of channel time.
  A collided packet is retried (auto-retransmit, RADIO_RETRY_COUNT = 2 in sensor_node/src/config.h,
  with delays that differ per sender); retries add to the load, solved as a fixed point. A packet
  is lost when every try collides. This is an average: two senders whose phases drift into line
  collide for a while, which is what the staggered retry delays are for.
- The serial line carries every frame of the receiver's radios unchanged, 10 bits per byte (8N1).

Frame sizes are PROTOCOL.md section 5: COBS(raw frame) + 0x00 = raw + 2 bytes, one radio payload.
HELLO goes out every 2 s and STATUS every 1 s per sensor (section 3).
"""

from __future__ import annotations

from dataclasses import dataclass

# ---- nRF24L01+ Product Specification v1.0 ---------------------------------------------------------
AIR_RATE_BPS = 2_000_000
PREAMBLE_BYTES = 1
ADDRESS_BYTES = 5
PCF_BITS = 9
CRC_BYTES = 2
T_STBY2A_US = 130.0
T_IRQ_US = 6.0  # at 2 Mbps (8.2 us at 1 Mbps)
SPI_CLOCK_HZ = 4_000_000
RADIO_PAYLOAD_MAX = 32

# ---- bodypad ---------------------------------------------------------------------------------------
RETRIES = 2  # RADIO_RETRY_COUNT
HELLO_PER_S = 0.5
STATUS_PER_S = 1.0
SERIAL_BITS_PER_BYTE = 10  # start + 8 data + stop
BAUD_RATES = (921_600, 115_200)

# PROTOCOL.md section 4: body sizes; raw frame = 2 header + body + 2 CRC; wire = raw + COBS byte + 0x00.
BODY_BYTES = {"HELLO": 17, "SAMPLE": 19, "SAMPLE_MAG": 25, "STATUS": 15}


def wire_bytes(packet_type: str) -> int:
    """Bytes of one frame on a byte stream, which is also one radio payload (PROTOCOL.md section 5)."""
    return 2 + BODY_BYTES[packet_type] + 2 + 2


def air_bits(payload_bytes: int) -> int:
    """Bits of one Enhanced ShockBurst packet carrying `payload_bytes` (0 for an ACK)."""
    return 8 * (PREAMBLE_BYTES + ADDRESS_BYTES + payload_bytes + CRC_BYTES) + PCF_BITS


def time_on_air_us(payload_bytes: int) -> float:
    return air_bits(payload_bytes) * 1e6 / AIR_RATE_BPS


def channel_busy_us(payload_bytes: int) -> float:
    """Channel time one acknowledged packet takes: packet, the receiver's RX-to-TX turnaround, ACK."""
    return time_on_air_us(payload_bytes) + T_STBY2A_US + time_on_air_us(0)


def t_esb_us(payload_bytes: int) -> float:
    """The sender's own time per acknowledged packet (T_ESB of the product specification)."""
    t_ul = 8 * payload_bytes * 1e6 / SPI_CLOCK_HZ
    return t_ul + 2 * T_STBY2A_US + time_on_air_us(payload_bytes) + time_on_air_us(0) + T_IRQ_US


@dataclass(frozen=True)
class Scenario:
    name: str
    radios: int  # receiver radios = sensor groups = channels, all on one receiver board
    sensors_per_radio: int
    rate_hz: float
    sample_type: str = "SAMPLE"


SCENARIOS = (
    Scenario("paper: one radio, 5 senders", 1, 5, 100),
    Scenario("one radio, 10 senders", 1, 10, 100),
    Scenario("bodypad default: 2 radios × 5", 2, 5, 100),
    Scenario("2 radios × 5, 9-axis", 2, 5, 100, "SAMPLE_MAG"),
    Scenario("2 radios × 5, 200 Hz", 2, 5, 200),
    Scenario("5 radios × 2, 200 Hz", 5, 2, 200),
)


def _per_sensor_traffic(s: Scenario) -> tuple[float, float, float, float]:
    """(packets/s, payload bytes/s, channel-busy us per s, sender T_ESB us per s) of one sensor."""
    flows = ((s.rate_hz, wire_bytes(s.sample_type)), (HELLO_PER_S, wire_bytes("HELLO")),
             (STATUS_PER_S, wire_bytes("STATUS")))
    packets = sum(rate for rate, _ in flows)
    payload = sum(rate * size for rate, size in flows)
    busy = sum(rate * channel_busy_us(size) for rate, size in flows)
    esb = sum(rate * t_esb_us(size) for rate, size in flows)
    return packets, payload, busy, esb


def collision_free(u: float, senders: int) -> float:
    """P(a packet overlaps no other sender's packet) when each sender holds a share `u` of the channel."""
    return max(0.0, 1.0 - 2.0 * u) ** (senders - 1)


def budget(s: Scenario) -> dict[str, float]:
    """All figures of one scenario; shares are fractions (0..1), rates per second."""
    packets, payload, busy_us, esb_us = _per_sensor_traffic(s)
    u0 = busy_us / 1e6  # one sensor's share of channel time, first tries only
    attempts = 1.0
    p_ok = collision_free(u0, s.sensors_per_radio)
    for _ in range(200):  # fixed point: retries add channel load, which lowers P(no collision)
        q = 1.0 - p_ok
        attempts = sum(q ** k for k in range(RETRIES + 1))
        p_new = collision_free(u0 * attempts, s.sensors_per_radio)
        if abs(p_new - p_ok) < 1e-12:
            break
        p_ok = p_new
    q = 1.0 - p_ok
    attempts = sum(q ** k for k in range(RETRIES + 1))
    sensors = s.radios * s.sensors_per_radio
    serial_bps = sensors * payload * SERIAL_BITS_PER_BYTE
    return {
        "sensors": sensors,
        "frame_bytes": wire_bytes(s.sample_type),
        "packets_per_s_per_radio": packets * s.sensors_per_radio,
        "payload_bps_per_radio": payload * 8 * s.sensors_per_radio,
        "payload_share_of_air": payload * 8 * s.sensors_per_radio / AIR_RATE_BPS,
        "channel_busy_share": u0 * attempts * s.sensors_per_radio,
        "p_collision_free": p_ok,
        "attempts_per_packet": attempts,
        "p_lost": q ** (RETRIES + 1),
        "node_radio_share": esb_us * attempts / 1e6,
        "serial_bps": serial_bps,
        **{f"serial_share_{baud}": serial_bps / baud for baud in BAUD_RATES},
    }


def frame_timing() -> list[dict[str, float]]:
    """Per packet type: wire bytes, bits on air, time on air, channel time, sender time (us)."""
    rows = []
    for name in ("SAMPLE", "SAMPLE_MAG", "HELLO", "STATUS"):
        size = wire_bytes(name)
        rows.append({"type": name, "wire_bytes": size, "air_bits": air_bits(size),
                     "on_air_us": time_on_air_us(size), "ack_us": time_on_air_us(0),
                     "busy_us": channel_busy_us(size), "t_esb_us": t_esb_us(size)})
    return rows


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def markdown_tables() -> str:
    """The two tables of firmware/README.md, exactly."""
    lines = [
        "| frame | wire bytes | bits on air | on air µs | ACK µs | channel µs (+130 turnaround) "
        "| sender T_ESB µs |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in frame_timing():
        lines.append(f"| {r['type']} | {r['wire_bytes']} | {r['air_bits']} | {r['on_air_us']:.1f} "
                     f"| {r['ack_us']:.1f} | {r['busy_us']:.1f} | {r['t_esb_us']:.1f} |")
    lines += [
        "",
        "| setup | radios × sensors | rate Hz | frame B | payload per radio | of 2 Mbps "
        "| channel busy per radio | no collision | tries per packet | lost after 2 retries "
        "| node radio time | serial (8N1) | of 921 600 Bd | of 115 200 Bd |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in SCENARIOS:
        b = budget(s)
        lines.append(
            f"| {s.name} | {s.radios} × {s.sensors_per_radio} | {s.rate_hz:g} | {b['frame_bytes']} "
            f"| {b['payload_bps_per_radio'] / 1000:.1f} kbit/s | {_pct(b['payload_share_of_air'])} "
            f"| {_pct(b['channel_busy_share'])} | {_pct(b['p_collision_free'])} "
            f"| {b['attempts_per_packet']:.2f} | {_pct(b['p_lost'])} | {_pct(b['node_radio_share'])} "
            f"| {b['serial_bps'] / 1000:.1f} kbit/s | {_pct(b['serial_share_921600'])} "
            f"| {_pct(b['serial_share_115200'])} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    print(markdown_tables(), end="")


if __name__ == "__main__":
    main()

__all__ = ["SCENARIOS", "Scenario", "air_bits", "budget", "channel_busy_us", "collision_free", "frame_timing",
           "markdown_tables", "t_esb_us", "time_on_air_us", "wire_bytes"]
