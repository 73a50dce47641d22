"""How much faster than real time the simulator runs: 10 sensors at 200 Hz through `sim://`.

For each built-in scenario (and the CMU walking clip when `$BODYPAD_DATA/cmu_bvh` is present) the
whole stream — motion, IMU synthesis, noise, quantisation and protocol framing, exactly what
``sim://NAME?speed=max`` delivers — is drained for a fixed stretch of simulated time, best of a few
runs. The factor is simulated seconds per wall-clock second of streaming; opening the source
(reading and building the scenario, parsing and retargeting a clip) is timed apart. As a reference,
the same number of SAMPLE frames is built one by one through `Sample` + `encode_packet`, the way a
simple sender would.

Usage: python bench/sim_speed.py [--seconds 20] [--repeats 3] [--json]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import best_of, data_dir, emit_json, print_table  # noqa: E402
from bodypad.errors import EndOfStream  # noqa: E402
from bodypad.protocol import Sample, encode_packet  # noqa: E402
from bodypad.transports import open_source  # noqa: E402

RATE_HZ = 200
SENSORS = 10


def drain(url: str, source=None) -> int:
    source = source or open_source(url)
    source.open()
    total = 0
    try:
        while True:
            total += sum(len(c.data) for c in source.read(0.1))
    except EndOfStream:
        pass
    source.close()
    return total


def encode_only(seconds: float) -> None:
    for tick in range(int(seconds * RATE_HZ)):
        for s in range(SENSORS):
            encode_packet(Sample(s, tick & 0xFFFF, tick * 5000, (1, -2, 2048), (3, 4, -5)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = parser.parse_args()

    sources = {name: f"sim://{name}" for name in ("still", "fps-demo", "flight-demo", "slides-demo", "calibration")}
    clip = data_dir() / "cmu_bvh" / "131_02.bvh"
    if clip.exists():
        sources["bvh:131_02"] = f"sim://bvh?file={clip}"
    else:
        print(f"(skipping the BVH source: {clip} not found; set BODYPAD_DATA)")
    rows, result = [], {"rate_hz": RATE_HZ, "sensors": SENSORS, "sim_seconds": args.seconds}
    factors = []
    open_source("sim://still")  # imports and first-use costs out of the way
    for label, base in sources.items():
        sep = "&" if "?" in base else "?"
        seconds = args.seconds if not label.startswith("bvh") else min(args.seconds, 10.0)
        url = f"{base}{sep}speed=max&rate_hz={RATE_HZ}&sensors={SENSORS}&duration_s={seconds}"
        setup = best_of(args.repeats, lambda url=url: open_source(url))
        sources_built = [open_source(url) for _ in range(args.repeats)]
        wall = best_of(args.repeats, lambda url=url, built=sources_built: drain(url, built.pop()))
        factor = seconds / wall
        factors.append(factor)
        key = label.replace("-", "_").replace(":", "_")
        rows.append([label, seconds, setup * 1000, wall * 1000, factor])
        result[f"realtime_factor_{key}"] = round(factor, 1)
        result[f"setup_ms_{key}"] = round(setup * 1000, 1)
    wall = best_of(args.repeats, lambda: encode_only(args.seconds))
    rows.append(["(reference: Sample + encode_packet per frame, no simulation)", args.seconds, 0.0, wall * 1000,
                 args.seconds / wall])
    result["realtime_factor_encode_only_reference"] = round(args.seconds / wall, 1)
    result["realtime_factor_min"] = round(min(factors), 1)
    print(f"sim:// at {RATE_HZ} Hz x {SENSORS} sensors, speed=max, best of {args.repeats}")
    print_table(["source", "sim s", "open ms", "stream ms", "x real time"], rows)
    if args.json:
        emit_json(result)


if __name__ == "__main__":
    main()
