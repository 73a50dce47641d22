"""Recordings from other IMU systems (phones, x-IMU3, Xsens exports) as CSV -> protocol frames.

One layout is accepted (full description in docs/recording.md):

- UTF-8 text (a byte-order mark is allowed), comma-separated, ``.`` as decimal point; quoted
  cells are allowed. Empty lines and lines whose first cell starts with ``#`` are ignored anywhere.
- The first other line is the header. Its first column is ``t_s``: time in seconds, strictly
  increasing from row to row (any origin). Every further column is ``NAME.QUANTITY_AXIS_UNIT``:
  NAME is the sensor's name (letters, digits, ``_``, ``-``), QUANTITY_AXIS one of ``acc_x acc_y
  acc_z gyr_x gyr_y gyr_z mag_x mag_y mag_z``, UNIT one of `UNITS` for that quantity:
  acc ``m_s2`` or ``g`` (standard gravity, 9.80665 m/s^2 exactly); gyr ``rad_s`` or ``deg_s``;
  mag ``uT`` or ``gauss`` (1 G = 100 uT exactly). Columns may come in any order.
- Each sensor needs all three acc and all three gyr axes; mag is optional (all three or none). All
  axes of one quantity of one sensor use the same unit.
- A cell that is empty or ``nan`` (any case) is missing. For one sensor in one row, the six acc/gyr
  cells are all present (a sample) or all missing (no sample from it in that row), and the three
  mag cells likewise; mag without acc/gyr is an error. Sensors at different rates share a file this
  way. A row where no sensor has a sample is allowed and produces nothing.

The output is what the sensors would have sent (spec: firmware/PROTOCOL.md): a HELLO per sensor
(ids 0, 1, ... in order of first appearance in the header, imu_model IMPORTED, full-scale ranges
from the arguments, odr_hz from the median sample interval, has_mag), then per sample a SAMPLE or
SAMPLE_MAG with seq counting from 0 (wrapping at 65536), t_device_us = round(t_s * 1e6) mod 2^32,
and values quantised to counts by `bodypad.protocol.scaling.counts_for` in the column's own unit
(so a value in g is scaled against acc_range_g directly, with no conversion error); values beyond
full scale are clipped to the int16 limits and counted per column.

Every layout problem raises `ImportFormatError` naming the file, line and column, what was
expected and what was found, and how to fix it.
"""

from __future__ import annotations

import csv
import math
import os
import re
import statistics
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

from bodypad.errors import ImportFormatError
from bodypad.protocol import Hello, ImuModel, Sample, encode_packet
from bodypad.protocol.chunk import Chunk
from bodypad.protocol.scaling import COUNTS_FULL_SCALE, STANDARD_GRAVITY_M_S2, counts_for

TIME_COLUMN = "t_s"
QUANTITIES = ("acc", "gyr", "mag")
AXES = ("x", "y", "z")

#: Accepted units per quantity, each with its exact factor to the protocol's unit
#: (acc: m/s^2, gyr: rad/s, mag: uT).
UNITS: dict[str, dict[str, float]] = {
    "acc": {"m_s2": 1.0, "g": STANDARD_GRAVITY_M_S2},
    "gyr": {"rad_s": 1.0, "deg_s": math.pi / 180.0},
    "mag": {"uT": 1.0, "gauss": 100.0},
}

#: Sensor names usable in a column name.
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-]+")
COLUMN_PATTERN = re.compile(r"(?P<name>[^.]+)\.(?P<quantity>[a-z]+)_(?P<axis>[a-z]+)_(?P<unit>.+)")

#: Default full-scale ranges announced in the HELLOs and used to quantise.
DEFAULT_ACC_RANGE_G = 16
DEFAULT_GYR_RANGE_DPS = 2000
DEFAULT_MAG_RANGE_UT = 4912

MAX_SENSORS = 255
_COLUMN_HELP = (
    "NAME.acc_{x,y,z}_{m_s2|g}, NAME.gyr_{x,y,z}_{rad_s|deg_s} or NAME.mag_{x,y,z}_{uT|gauss}"
)


@dataclass
class _Sensor:
    """Header facts and running state of one sensor while reading rows."""

    name: str
    sensor_id: int
    columns: dict[str, dict[str, int]] = field(default_factory=dict)  # quantity -> axis -> column index
    units: dict[str, tuple[str, int]] = field(default_factory=dict)  # quantity -> (unit, first column index)
    seq: int = 0
    samples: int = 0
    times_s: list[float] = field(default_factory=list)

    @property
    def has_mag(self) -> bool:
        return "mag" in self.columns


@dataclass(frozen=True)
class CsvImport:
    """A CSV file turned into protocol frames.

    `hello_chunk` holds every sensor's HELLO frame at the first sample's time; `row_chunks` one
    chunk per row that has any sample, all sensors' frames of that row, `t_s` = the row's time.
    `clipped` counts values beyond full scale per column name; `samples` counts samples per sensor.
    """

    path: Path
    sensor_names: dict[int, str]
    hellos: tuple[Hello, ...]
    hello_chunk: Chunk
    row_chunks: tuple[Chunk, ...]
    samples: dict[str, int]
    clipped: dict[str, int]
    rows: int

    @property
    def chunks(self) -> list[Chunk]:
        """The HELLO chunk followed by every row chunk."""
        return [self.hello_chunk, *self.row_chunks]

    @property
    def clipped_total(self) -> int:
        return sum(self.clipped.values())


def _where(path: Path, line: int, column: int | None = None, name: str | None = None) -> str:
    where = f"{path}, line {line}"
    if column is not None:
        where += f", column {column + 1}"
        if name is not None:
            where += f" ({name!r})"
    return where


def _column_problem(path: Path, line: int, index: int, name: str) -> ImportFormatError:
    """Why header cell `name` is not a valid column, as an error."""
    where = _where(path, line, index, name)
    if not name:
        return ImportFormatError(
            f"{where}: empty column name; expected {_COLUMN_HELP}: name the column or remove the extra "
            "comma (a trailing comma makes an empty column)"
        )
    match = COLUMN_PATTERN.fullmatch(name)
    if match is None:
        return ImportFormatError(
            f"{where}: unknown column; expected {_COLUMN_HELP}, found {name!r}: rename the column to that "
            "form or delete it"
        )
    sensor, quantity, axis, unit = match.group("name", "quantity", "axis", "unit")
    if NAME_PATTERN.fullmatch(sensor) is None:
        return ImportFormatError(
            f"{where}: sensor name {sensor!r} has characters other than letters, digits, '_' and '-': "
            "rename the sensor in every one of its columns"
        )
    if quantity not in UNITS:
        return ImportFormatError(
            f"{where}: unknown quantity {quantity!r}; expected acc, gyr or mag: rename the column or "
            f"delete it (expected form {_COLUMN_HELP})"
        )
    if axis not in AXES:
        return ImportFormatError(
            f"{where}: unknown axis {axis!r}; expected x, y or z: rename the column"
        )
    known = " or ".join(UNITS[quantity])
    return ImportFormatError(
        f"{where}: unknown unit {unit!r} for {quantity}; expected {known}: convert the values to one "
        f"of these units and rename the column, e.g. {sensor}.{quantity}_{axis}_{next(iter(UNITS[quantity]))}"
    )


def _parse_header(path: Path, line: int, header: list[str]) -> list[_Sensor]:
    """Sensors in order of first appearance, with their column indices; raises on any layout error."""
    cells = [c.strip() for c in header]
    if cells[0] != TIME_COLUMN:
        hint = ""
        if len(cells) == 1 and ";" in cells[0]:
            hint = " (the file seems to use ';' between cells: use ',')"
        raise ImportFormatError(
            f"{_where(path, line, 0, cells[0])}: expected the time column {TIME_COLUMN!r} first, "
            f"found {cells[0]!r}{hint}: put the time in seconds in the first column and name it t_s"
        )
    sensors: dict[str, _Sensor] = {}
    seen: dict[str, int] = {}
    for index, name in enumerate(cells[1:], start=1):
        if name in seen or name == TIME_COLUMN:
            first = seen.get(name, 0)
            raise ImportFormatError(
                f"{_where(path, line, index, name)}: duplicate column, already column {first + 1}: "
                "keep one of them"
            )
        seen[name] = index
        match = COLUMN_PATTERN.fullmatch(name)
        if (match is None or NAME_PATTERN.fullmatch(match["name"]) is None or match["quantity"] not in UNITS
                or match["axis"] not in AXES or match["unit"] not in UNITS[match["quantity"]]):
            raise _column_problem(path, line, index, name)
        sensor_name, quantity, axis, unit = match.group("name", "quantity", "axis", "unit")
        sensor = sensors.get(sensor_name)
        if sensor is None:
            if len(sensors) >= MAX_SENSORS:
                raise ImportFormatError(
                    f"{_where(path, line, index, name)}: more than {MAX_SENSORS} sensors; "
                    "split the file into several"
                )
            sensor = sensors[sensor_name] = _Sensor(sensor_name, len(sensors))
        if quantity in sensor.units and sensor.units[quantity][0] != unit:
            first_unit, first_index = sensor.units[quantity]
            raise ImportFormatError(
                f"{_where(path, line, index, name)}: mixed units for {sensor_name}.{quantity}; expected "
                f"{first_unit} as in column {first_index + 1} ({cells[first_index]!r}), found {unit}: use "
                f"one unit for all axes of {sensor_name}.{quantity}"
            )
        sensor.units.setdefault(quantity, (unit, index))
        sensor.columns.setdefault(quantity, {})[axis] = index
    if not sensors:
        raise ImportFormatError(
            f"{_where(path, line)}: no sensor columns after t_s; expected columns {_COLUMN_HELP}"
        )
    for sensor in sensors.values():
        for quantity in QUANTITIES:
            present = sensor.columns.get(quantity, {})
            if quantity == "mag" and not present:
                continue
            missing = [a for a in AXES if a not in present]
            if missing:
                unit = sensor.units.get(quantity, (next(iter(UNITS[quantity])), 0))[0]
                wanted = ", ".join(f"{sensor.name}.{quantity}_{a}_{unit}" for a in missing)
                found = ", ".join(f"{quantity}_{a}" for a in AXES if a in present) or "none"
                optional = " (mag is optional: give all three axes or none)" if quantity == "mag" else ""
                raise ImportFormatError(
                    f"{_where(path, line)}: sensor {sensor.name!r} is missing {quantity} axes; expected "
                    f"x, y and z, found {found}{optional}: add the column(s) {wanted}"
                )
    return list(sensors.values())


def _full_scale(quantity: str, unit: str, acc_range_g: int, gyr_range_dps: int, mag_range_uT: int) -> float:
    """Full scale of `quantity` expressed in the column's `unit`, so quantising needs no conversion."""
    if quantity == "acc":
        return float(acc_range_g) if unit == "g" else acc_range_g * STANDARD_GRAVITY_M_S2
    if quantity == "gyr":
        return float(gyr_range_dps) if unit == "deg_s" else math.radians(gyr_range_dps)
    return float(mag_range_uT) if unit == "uT" else mag_range_uT / 100.0


def _odr_hz(times_s: list[float]) -> int:
    """Output data rate from the median sample interval, in whole Hz (0 when unknown), u16-bounded."""
    if len(times_s) < 2:
        return 0
    median_dt_s = statistics.median(b - a for a, b in zip(times_s, times_s[1:], strict=False))
    return max(1, min(65535, round(1.0 / median_dt_s)))


def import_csv(
    path: str | os.PathLike[str],
    acc_range_g: int = DEFAULT_ACC_RANGE_G,
    gyr_range_dps: int = DEFAULT_GYR_RANGE_DPS,
    mag_range_uT: int = DEFAULT_MAG_RANGE_UT,
) -> CsvImport:
    """Read a CSV in the layout above and build the frames its sensors would have sent.

    Ranges: `acc_range_g` in +-g (1..255), `gyr_range_dps` in +-deg/s (1..65535), `mag_range_uT`
    in +-uT (1..65535), as announced in HELLO. Raises `ImportFormatError` for any layout problem
    and `OSError` when the file cannot be opened.
    """
    if not (1 <= acc_range_g <= 255 and 1 <= gyr_range_dps <= 65535 and 1 <= mag_range_uT <= 65535):
        raise ValueError("ranges must be acc 1..255 g, gyr 1..65535 deg/s, mag 1..65535 uT")
    path = Path(path)
    sensors: list[_Sensor] = []
    header_line = 0
    plan: list[tuple[_Sensor, list[tuple[int, float, str]]]] = []  # per sensor: (column, full scale, name)
    clipped: dict[str, int] = {}
    row_chunks: list[Chunk] = []
    rows = 0
    previous_t: tuple[float, int] | None = None
    header: list[str] = []
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            for row in reader:
                line = reader.line_num
                if not row or not any(c.strip() for c in row) or row[0].lstrip().startswith("#"):
                    continue
                if not sensors:
                    header_line = line
                    header = [c.strip() for c in row]
                    sensors = _parse_header(path, line, row)
                    for sensor in sensors:
                        columns = []
                        for quantity in QUANTITIES:
                            if quantity not in sensor.columns:
                                continue
                            unit = sensor.units[quantity][0]
                            scale = _full_scale(quantity, unit, acc_range_g, gyr_range_dps, mag_range_uT)
                            for axis in AXES:
                                index = sensor.columns[quantity][axis]
                                columns.append((index, scale, header[index]))
                        plan.append((sensor, columns))
                    continue
                if len(row) != len(header):
                    hint = ""
                    if len(row) > len(header):
                        hint = " (a decimal comma? use '.' as the decimal point)"
                    raise ImportFormatError(
                        f"{_where(path, line)}: expected {len(header)} cells as in the header (line "
                        f"{header_line}), found {len(row)}{hint}: give every row one cell per column, empty "
                        "cells for missing values"
                    )
                rows += 1
                t_s = _number(path, line, 0, TIME_COLUMN, row[0])
                if t_s is None:
                    raise ImportFormatError(
                        f"{_where(path, line, 0, TIME_COLUMN)}: expected a time in seconds, found an empty "
                        "cell: every row needs its time"
                    )
                if previous_t is not None and not t_s > previous_t[0]:
                    raise ImportFormatError(
                        f"{_where(path, line, 0, TIME_COLUMN)}: time must increase from row to row; "
                        f"expected more than {previous_t[0]!r} (line {previous_t[1]}), found {t_s!r}: sort "
                        "the rows by time and merge rows with the same time"
                    )
                previous_t = (t_s, line)
                t_device_us = round(t_s * 1e6) % (1 << 32)
                frames: list[bytes] = []
                for sensor, columns in plan:
                    cells = [_number(path, line, index, name, row[index]) for index, _, name in columns]
                    if None in cells:
                        values = _present_values(path, line, sensor.name, columns, cells)
                        if not values:
                            continue  # no sample from this sensor in this row
                    else:
                        values = cast(list[float], cells)
                    counts = [counts_for(v, scale) for v, (_, scale, _) in zip(values, columns, strict=False)]
                    for i, c in enumerate(counts):
                        if c == 32767 or c == -32768:  # at the limit: was it clipped?
                            raw = round(values[i] / columns[i][1] * COUNTS_FULL_SCALE)
                            if raw > 32767 or raw < -32768:
                                clipped[columns[i][2]] = clipped.get(columns[i][2], 0) + 1
                    has_mag_here = len(counts) == 9
                    sample = Sample(
                        sensor.sensor_id, sensor.seq, t_device_us,
                        (counts[0], counts[1], counts[2]), (counts[3], counts[4], counts[5]),
                        (counts[6], counts[7], counts[8]) if has_mag_here else None,
                    )
                    frames.append(encode_packet(sample))
                    sensor.seq = (sensor.seq + 1) % 65536
                    sensor.samples += 1
                    sensor.times_s.append(t_s)
                if frames:
                    row_chunks.append(Chunk(t_s, b"".join(frames)))
    except UnicodeDecodeError as exc:
        raise ImportFormatError(
            f"{path}: not UTF-8 text (byte {exc.start}): export the CSV as UTF-8"
        ) from None
    except csv.Error as exc:
        raise ImportFormatError(
            f"{path}: not readable as CSV ({exc}): export it as plain comma-separated text"
        ) from None
    if not sensors:
        raise ImportFormatError(
            f"{path}: no header line; expected a first line 't_s,{_COLUMN_HELP}': add the header"
        )
    if not row_chunks:
        raise ImportFormatError(
            f"{path}: no samples after the header (line {header_line}); expected rows of numbers: "
            "add data rows"
        )
    hellos = tuple(
        Hello(
            sensor_id=s.sensor_id, imu_model=int(ImuModel.IMPORTED), acc_range_g=acc_range_g,
            gyr_range_dps=gyr_range_dps, mag_range_uT=mag_range_uT if s.has_mag else 0,
            odr_hz=_odr_hz(s.times_s), firmware=(0, 0, 0), uid=zlib.crc32(s.name.encode()), has_mag=s.has_mag,
        )
        for s in sensors
    )
    hello_chunk = Chunk(row_chunks[0].t_s, b"".join(encode_packet(h) for h in hellos))
    return CsvImport(
        path=path,
        sensor_names={s.sensor_id: s.name for s in sensors},
        hellos=hellos,
        hello_chunk=hello_chunk,
        row_chunks=tuple(row_chunks),
        samples={s.name: s.samples for s in sensors},
        clipped=clipped,
        rows=rows,
    )


def _number(path: Path, line: int, index: int, name: str, cell: str) -> float | None:
    """A cell's value; None when empty or nan; raises for text, infinities and ``1_000``-style digits."""
    try:
        value = float(cell)
    except ValueError:
        if not cell.strip():
            return None
        value = math.inf  # reported below
    if value != value:  # nan
        return None
    if value in (math.inf, -math.inf) or "_" in cell:
        raise ImportFormatError(
            f"{_where(path, line, index, name)}: expected a finite number (or an empty cell for no sample), "
            f"found {cell.strip()!r}: fix or empty the cell"
        )
    return value


def _present_values(
    path: Path, line: int, sensor: str, columns: list[tuple[int, float, str]], values: list[float | None],
) -> list[float]:
    """For a row with missing cells: the six acc/gyr values (mag is then absent), or [] for no sample.

    Raises when a group (acc/gyr, mag) is partly filled, or mag comes without acc/gyr.
    """
    motion, mag = values[:6], values[6:]
    _check_group(path, line, columns[:6], motion, sensor, "acc/gyr")
    if mag:
        _check_group(path, line, columns[6:], mag, sensor, "mag")
    if motion[0] is None:
        if mag and mag[0] is not None:
            raise ImportFormatError(
                f"{_where(path, line, columns[6][0], columns[6][2])}: {sensor} has mag values but no acc/gyr "
                "values in this row; expected acc/gyr with every mag sample: fill the acc/gyr cells or empty "
                "the mag cells"
            )
        return []
    return [v for v in motion if v is not None]


def _check_group(
    path: Path, line: int, columns: list[tuple[int, float, str]], values: list[float | None], sensor: str,
    group: str,
) -> None:
    """All of a group's cells present, or all missing; otherwise an error naming the first odd one."""
    present = [v is not None for v in values]
    if all(present) or not any(present):
        return
    gap = present.index(False)
    have = present.index(True)
    index, _, name = columns[gap]
    raise ImportFormatError(
        f"{_where(path, line, index, name)}: {sensor} has some {group} values in this row but not this one "
        f"(column {columns[have][0] + 1} {columns[have][2]!r} has a value); expected all {group} cells of a "
        "sample filled or all empty: fill this cell or empty the others"
    )


__all__ = [
    "DEFAULT_ACC_RANGE_G", "DEFAULT_GYR_RANGE_DPS", "DEFAULT_MAG_RANGE_UT", "UNITS", "CsvImport",
    "import_csv",
]
