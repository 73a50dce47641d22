"""CSV import: real CSV files decoded through the protocol framer, units, layout errors, mixed rates."""

from __future__ import annotations

import math
import random
from pathlib import Path

import pytest

from bodypad.errors import ImportFormatError
from bodypad.files.csv_import import import_csv
from bodypad.protocol import Framer, Hello, ImuModel, Sample
from bodypad.protocol.scaling import STANDARD_GRAVITY_M_S2, Scale, counts_for

AXES = "xyz"


def columns(name: str, acc: str = "m_s2", gyr: str = "rad_s", mag: str | None = None) -> list[str]:
    cols = [f"{name}.acc_{a}_{acc}" for a in AXES] + [f"{name}.gyr_{a}_{gyr}" for a in AXES]
    if mag:
        cols += [f"{name}.mag_{a}_{mag}" for a in AXES]
    return cols


def write_csv(path: Path, header: list[str], rows: list[list[object]]) -> Path:
    def cell(v: object) -> str:
        return "" if v is None else (repr(v) if isinstance(v, float) else str(v))

    path.write_text(",".join(header) + "\n" + "".join(",".join(cell(v) for v in row) + "\n" for row in rows))
    return path


def decode(chunks) -> list:
    framer = Framer()
    packets = [p for c in chunks for p in framer.feed(c.data)]
    assert framer.stats.frames_bad == 0 and framer.stats.bytes_discarded == 0
    return packets


def to_si(value: float, unit: str) -> float:
    return value * {"m_s2": 1.0, "g": STANDARD_GRAVITY_M_S2, "rad_s": 1.0, "deg_s": math.pi / 180,
                    "uT": 1.0, "gauss": 100.0}[unit]


def near(counts: int, per_count: float, value: float) -> bool:
    """Scaled counts within half a quantisation step of `value` (rounding to nearest)."""
    return abs(counts * per_count - value) <= per_count / 2 * (1 + 1e-9)


def test_three_sensors_decode_to_hello_and_samples(tmp_path):
    """chest (m/s^2, rad/s, uT mag), left_arm (g, deg/s), right_arm (m/s^2, deg/s), 200 Hz."""
    rng = random.Random(11)
    units = {"chest": ("m_s2", "rad_s", "uT"), "left_arm": ("g", "deg_s", None),
             "right_arm": ("m_s2", "deg_s", None)}
    limits = {"m_s2": 150.0, "g": 15.0, "rad_s": 34.0, "deg_s": 1990.0, "uT": 4900.0}
    header = ["t_s"] + [c for name, (a, g, m) in units.items() for c in columns(name, a, g, m)]
    rows = []
    for i in range(400):
        row: list[object] = [1.5 + i * 0.005]
        for col in header[1:]:
            unit = col.rsplit(".", 1)[1].split("_", 2)[2]
            row.append(rng.uniform(-limits[unit], limits[unit]))
        rows.append(row)
    path = write_csv(tmp_path / "three.csv", header, rows)
    result = import_csv(path)
    assert result.sensor_names == {0: "chest", 1: "left_arm", 2: "right_arm"}
    assert result.rows == 400 and len(result.row_chunks) == 400 and result.clipped == {}
    assert result.hello_chunk.t_s == 1.5 and [c.t_s for c in result.row_chunks] == [r[0] for r in rows]
    packets = decode(result.chunks)
    hellos, samples = packets[:3], packets[3:]
    assert all(isinstance(h, Hello) for h in hellos)
    for sensor_id, hello in enumerate(hellos):
        assert hello.sensor_id == sensor_id and hello.imu_model == ImuModel.IMPORTED
        assert (hello.acc_range_g, hello.gyr_range_dps, hello.odr_hz) == (16, 2000, 200)
        assert hello.has_mag == (sensor_id == 0) and hello.mag_range_uT == (4912 if sensor_id == 0 else 0)
    assert result.hellos == tuple(hellos)
    assert len(samples) == 1200 and all(isinstance(s, Sample) for s in samples)
    for i, row in enumerate(rows):
        col = 1
        for sensor_id, (acc_u, gyr_u, mag_u) in enumerate(units.values()):
            sample = samples[3 * i + sensor_id]
            assert (sample.sensor_id, sample.seq) == (sensor_id, i)
            assert sample.t_device_us == round(row[0] * 1e6)
            scale = Scale.from_hello(hellos[sensor_id])
            n_axes = 9 if mag_u else 6
            values = row[col:col + n_axes]
            col += n_axes
            for axis in range(3):
                assert near(sample.acc_raw[axis], scale.acc_m_s2_per_count, to_si(values[axis], acc_u))
                assert near(sample.gyr_raw[axis], scale.gyr_rad_s_per_count, to_si(values[3 + axis], gyr_u))
            if mag_u:
                for axis in range(3):
                    assert near(sample.mag_raw[axis], scale.mag_uT_per_count, values[6 + axis])
            else:
                assert sample.mag_raw is None


def test_unit_conversions_are_exact(tmp_path):
    """Values on the count grid come out as exactly those counts in every unit of the set."""
    ks = [-32768, -16384, -1, 0, 1, 77, 16384, 32767]
    step_g, step_dps, step_ut = 16 / 32768, 2000 / 32768, 4912 / 32768
    header = ["t_s"] + columns("g", "g", "deg_s", "gauss") + columns("si", "m_s2", "rad_s", "uT")
    rows = []
    for i, k in enumerate(ks):
        native = [k * step_g] * 3 + [k * step_dps] * 3 + [k * step_ut / 100] * 3
        si = [k * step_g * STANDARD_GRAVITY_M_S2] * 3 + [math.radians(k * step_dps)] * 3 + [k * step_ut] * 3
        rows.append([i * 0.01] + native + si)
    result = import_csv(write_csv(tmp_path / "units.csv", header, rows))
    samples = [p for p in decode(result.chunks) if isinstance(p, Sample)]
    for i, k in enumerate(ks):
        for sample in samples[2 * i:2 * i + 2]:
            assert sample.acc_raw == sample.gyr_raw == sample.mag_raw == (k, k, k)
    # Off-grid values: quantised in the column's own unit with the shared counts_for.
    path = write_csv(tmp_path / "g.csv", ["t_s"] + columns("a", "g", "deg_s"),
                     [[0.0, 0.3, -1.7, 9.99, 12.3, -45.6, 0.01]])
    sample = decode(import_csv(path).chunks)[1]
    assert sample.acc_raw == (counts_for(0.3, 16), counts_for(-1.7, 16), counts_for(9.99, 16))
    assert sample.gyr_raw == (counts_for(12.3, 2000), counts_for(-45.6, 2000), counts_for(0.01, 2000))


def test_ranges_from_arguments_and_clipping_is_counted(tmp_path):
    header = ["t_s"] + columns("a", "g", "deg_s")
    path = write_csv(tmp_path / "clip.csv", header, [[0.0, 3.0, -5.0, 1.0, 300.0, 0.0, 0.0],
                                                      [0.01, 1.0, 1.0, 1.0, -600.0, 0.0, 0.0]])
    result = import_csv(path, acc_range_g=4, gyr_range_dps=500)
    assert result.hellos[0].acc_range_g == 4 and result.hellos[0].gyr_range_dps == 500
    assert result.clipped == {"a.acc_y_g": 1, "a.gyr_x_deg_s": 1} and result.clipped_total == 2
    first, second = (p for p in decode(result.chunks) if isinstance(p, Sample))
    assert first.acc_raw == (24576, -32768, 8192) and first.gyr_raw[0] == 19661
    assert second.gyr_raw[0] == -32768


def test_mixed_rates_share_a_file(tmp_path):
    """fast at 100 Hz, slow at 25 Hz (empty cells between), mag at 50 Hz on fast (NaN between)."""
    header = ["t_s"] + columns("fast", mag="uT") + columns("slow")
    rows = []
    for i in range(200):
        fast = [0.1, 0.2, 9.8, 0.0, 0.0, 0.01] + ([20.0, -5.0, 40.0] if i % 2 == 0 else ["NaN"] * 3)
        slow = [0.0, 0.0, 9.8, 0.1, 0.1, 0.1] if i % 4 == 0 else [""] * 6
        rows.append([i * 0.01] + fast + slow)
    rows.append([2.0] + [""] * 15)  # a row with no sample at all produces no chunk
    result = import_csv(write_csv(tmp_path / "mixed.csv", header, rows))
    assert result.samples == {"fast": 200, "slow": 50} and len(result.row_chunks) == 200
    packets = decode(result.chunks)
    hellos = [p for p in packets if isinstance(p, Hello)]
    assert [h.odr_hz for h in hellos] == [100, 25] and [h.has_mag for h in hellos] == [True, False]
    fast = [p for p in packets if isinstance(p, Sample) and p.sensor_id == 0]
    slow = [p for p in packets if isinstance(p, Sample) and p.sensor_id == 1]
    assert [s.seq for s in fast] == list(range(200)) and [s.seq for s in slow] == list(range(50))
    assert [s.mag_raw is not None for s in fast] == [i % 2 == 0 for i in range(200)]
    assert [s.t_device_us for s in slow] == [round(i * 0.04 * 1e6) for i in range(50)]
    assert len(decode(result.row_chunks[1:2])) == 1 and len(decode(result.row_chunks[4:5])) == 2


def test_comments_blank_lines_bom_and_spaces(tmp_path):
    path = tmp_path / "c.csv"
    header = ",".join(["t_s"] + columns("chest"))
    path.write_text("\ufeff# exported by a phone\n\n" + header.replace(",", ", ") + "\n"
                    "0.0, 0, 0, 9.8, 0, 0, 0\n# a note\n\n0.01,0,0,9.8,0,0,1e-3\n", encoding="utf-8")
    result = import_csv(path)
    assert result.rows == 2 and result.sensor_names == {0: "chest"}


def test_sequence_and_device_clock_wrap(tmp_path):
    header = ["t_s"] + columns("a")
    rows = [[4294.967 + i * 0.0001, 0, 0, 0, 0, 0, 0] for i in range(65540)]
    samples = [p for p in decode(import_csv(write_csv(tmp_path / "w.csv", header, rows)).chunks)
               if isinstance(p, Sample)]
    assert [s.seq for s in samples[65534:65539]] == [65534, 65535, 0, 1, 2]
    assert all(s.t_device_us == round(r[0] * 1e6) % 2**32 for s, r in zip(samples, rows, strict=True))
    assert samples[0].t_device_us > samples[-1].t_device_us  # wrapped past 2^32 us


HEADER_CASES = [
    # (header, line, column, words expected in the message)
    ("time,a.acc_x_m_s2", 1, 1, ["'time'", "expected the time column 't_s'"]),
    ("t_s;a.acc_x_m_s2", 1, 1, ["';'"]),
    ("t_s," + ",".join(columns("a")) + ",a.quat_w", 1, 8, ["'a.quat_w'", "unknown"]),
    ("t_s," + ",".join(columns("a")) + ",a.temp_c", 1, 8, ["'a.temp_c'", "unknown"]),
    ("t_s,a.acc_x_ms2,a.acc_y_ms2,a.acc_z_ms2", 1, 2, ["unknown unit 'ms2'", "m_s2 or g"]),
    ("t_s,a.acc_w_g", 1, 2, ["unknown axis 'w'"]),
    ("t_s,left arm.acc_x_g", 1, 2, ["sensor name 'left arm'"]),
    ("t_s,a.acc_x_g,a.acc_y_m_s2,a.acc_z_g", 1, 3, ["mixed units", "expected g", "found m_s2", "column 2"]),
    ("t_s,a.acc_x_g,a.acc_y_g,a.gyr_x_rad_s,a.gyr_y_rad_s,a.gyr_z_rad_s", 1, None,
     ["sensor 'a' is missing acc axes", "found acc_x, acc_y", "add the column(s) a.acc_z_g"]),
    ("t_s,a.acc_x_g,a.acc_y_g,a.acc_z_g", 1, None, ["missing gyr axes", "found none"]),
    ("t_s," + ",".join(columns("a")) + ",a.mag_x_uT", 1, None, ["missing mag axes", "mag is optional"]),
    ("t_s," + ",".join(columns("a")) + ",a.acc_x_m_s2", 1, 8, ["duplicate column, already column 2"]),
    ("t_s," + ",".join(columns("a")) + ",", 1, 8, ["empty column name", "trailing comma"]),
    ("t_s", 1, None, ["no sensor columns"]),
]


@pytest.mark.parametrize(("header", "line", "column", "words"), HEADER_CASES)
def test_malformed_header(tmp_path, header, line, column, words):
    path = tmp_path / "bad.csv"
    path.write_text(header + "\n0.0" + ",0" * (header.count(",")) + "\n")
    with pytest.raises(ImportFormatError) as info:
        import_csv(path)
    message = str(info.value)
    assert str(path) in message and f"line {line}" in message and "\n" not in message
    if column is not None:
        assert f"column {column}" in message
    for word in words:
        assert word in message


GOOD_HEADER = ",".join(["t_s"] + columns("a", mag="uT"))
ROW = "0,0,9.8,0,0,0,20,0,40"

ROW_CASES = [
    # (data lines after the header, line, column, words)
    ([f"0.0,{ROW}", "0.01,0,abc,9.8,0,0,0,20,0,40"], 3, 3, ["'a.acc_y_m_s2'", "expected a finite number",
                                                            "found 'abc'"]),
    ([f"0.0,{ROW}", "0.01,0,0,inf,0,0,0,20,0,40"], 3, 4, ["found 'inf'"]),
    ([f"0.02,{ROW}", f"0.01,{ROW}"], 3, 1, ["'t_s'", "expected more than 0.02 (line 2), found 0.01", "sort"]),
    ([f"0.0,{ROW}", f"0.0,{ROW}"], 3, 1, ["time must increase"]),
    ([f",{ROW}"], 2, 1, ["every row needs its time"]),
    ([f"0.0,{ROW},7"], 2, None, ["expected 10 cells", "found 11", "decimal comma"]),
    (["0.0,0,0,9.8,0,0"], 2, None, ["expected 10 cells", "found 6"]),
    (["0.0,0,,9.8,0,0,0,20,0,40"], 2, 3, ["some acc/gyr values", "column 2 'a.acc_x_m_s2' has a value"]),
    (["0.0,0,0,9.8,0,0,0,20,,40"], 2, 9, ["some mag values"]),
    (["0.0,,,,,,,20,0,40"], 2, 8, ["mag values but no acc/gyr"]),
    ([], 1, None, ["no samples after the header"]),
    ([",,,,,,,,,", ""], 1, None, ["no samples"]),
]


@pytest.mark.parametrize(("data", "line", "column", "words"), ROW_CASES)
def test_malformed_rows(tmp_path, data, line, column, words):
    path = tmp_path / "rows.csv"
    path.write_text(GOOD_HEADER + "\n" + "".join(d + "\n" for d in data))
    with pytest.raises(ImportFormatError) as info:
        import_csv(path)
    message = str(info.value)
    assert str(path) in message and "\n" not in message
    assert f"line {line}" in message
    if column is not None:
        assert f"column {column}" in message
    for word in words:
        assert word in message


def test_not_text_and_empty(tmp_path):
    binary = tmp_path / "b.csv"
    binary.write_bytes(b"t_s,\xff\xfe\x00\x01")
    with pytest.raises(ImportFormatError, match=r"b\.csv: not UTF-8 text.*export the CSV as UTF-8"):
        import_csv(binary)
    empty = tmp_path / "e.csv"
    empty.write_text("# only a comment\n")
    with pytest.raises(ImportFormatError, match=r"e\.csv: no header line"):
        import_csv(empty)
