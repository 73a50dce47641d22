"""Every value that crosses a stage boundary, and the stage protocols (DESIGN.md, "The pipeline").

The chain: `Tick` (or a `TickBlock` of them) -> fusion -> `Orientations` -> skeleton -> `Pose`
(`bodypad.core.pose`) -> features -> `FeatureTick` -> rules -> list of `bodypad.events.InputEvent`
-> output. Stages are typed by what they take and give (`Stage`); the pipeline is the only module
that chains them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol

import numpy as np

from bodypad.core.feature_catalog import FeatureFrame
from bodypad.pipeline.sensors import SensorTable
from bodypad.protocol import Decoded, Packet

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Tick:
    """What one read delivered: packets in stream order, on the source clock."""

    t_s: float
    packets: tuple[Packet, ...]
    sensors: SensorTable


@dataclass(frozen=True, slots=True, eq=False)
class TickBlock:
    """Consecutive ticks decoded together (a replay at full speed): `t_s` (T,) each tick's source time,
    `decoded` every packet of them column-wise (`bodypad.protocol.Decoded`), `sample_tick` (N,) and
    `other_tick` (one per ``decoded.others`` entry) the tick each belongs to."""

    t_s: tuple[float, ...]
    decoded: Decoded
    sample_tick: np.ndarray
    other_tick: tuple[int, ...]
    sensors: SensorTable

    def split(self, n: int) -> tuple[TickBlock, TickBlock]:
        """The first `n` ticks and the rest, as two blocks."""
        r = int(np.searchsorted(self.sample_tick, n, side="left"))
        samples, others = self.decoded.samples, self.decoded.others
        head_others = tuple(o for o, j in zip(others, self.other_tick, strict=True) if j < n)
        tail_others = tuple((before - r, end, packet)
                            for (before, end, packet), j in zip(others, self.other_tick, strict=True) if j >= n)
        head = TickBlock(self.t_s[:n], Decoded(samples.take(slice(0, r)), head_others), self.sample_tick[:r],
                         self.other_tick[:len(head_others)], self.sensors)
        tail = TickBlock(self.t_s[n:], Decoded(samples.take(slice(r, None)), tail_others), self.sample_tick[r:] - n,
                         tuple(j - n for j in self.other_tick[len(head_others):]), self.sensors)
        return head, tail

    def ticks(self) -> list[Tick]:
        """The same as one `Tick` each (packets in stream order), for a stage that takes ticks one by one."""
        packets: list[list[Packet]] = [[] for _ in self.t_s]
        samples = self.decoded.samples.packets()
        tick_of = self.sample_tick.tolist()
        done = 0
        for (before, _end, packet), j in zip(self.decoded.others, self.other_tick, strict=True):
            for i in range(done, before):
                packets[tick_of[i]].append(samples[i])
            packets[j].append(packet)
            done = before
        for i in range(done, len(samples)):
            packets[tick_of[i]].append(samples[i])
        return [Tick(t, tuple(p), self.sensors) for t, p in zip(self.t_s, packets, strict=True)]


@dataclass(frozen=True, slots=True)
class Orientations:
    """Per-sensor orientation after one tick: (4,) quaternion (w, x, y, z), sensor (mounted) to world.

    `updated` holds the sensors that had a new sample in this tick; their health is in
    `FusionStage.status()` (built on request, not per tick). `acc_m_s2` / `gyr_rad_s`: the latest
    sample of each updated sensor, scaled and mounted (the filter's input frame), for step detectors.
    `earlier`: for the sensors named in `FusionStage.earlier_for`, the tick's samples before the latest
    one, oldest first, as ``(age_s, acc_m_s2, gyr_rad_s)`` (age: device-clock seconds before the latest
    sample), so that a detector sees every sample when a tick holds several.
    """

    t_s: float
    quat: dict[int, np.ndarray]
    updated: frozenset[int]
    acc_m_s2: dict[int, tuple[float, float, float]] = field(default_factory=dict)
    gyr_rad_s: dict[int, tuple[float, float, float]] = field(default_factory=dict)
    earlier: dict[int, list[tuple[float, Vec3, Vec3]]] = field(default_factory=dict)


class FeatureTick(NamedTuple):
    """What the features stage hands the rules stage each tick: source time and the feature frame."""

    t_s: float
    features: FeatureFrame


class Stage(Protocol):
    """One step of the pipeline."""

    name: str

    def process(self, value: Any) -> Any:
        """Transform the previous stage's value; return None when there is nothing to pass on."""

    def close(self) -> None:
        """Release what the stage holds (outputs release every held input here)."""


