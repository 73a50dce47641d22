"""Every value that crosses a stage boundary, and the stage protocols (DESIGN.md, "The pipeline").

The chain: `Tick` (or a `TickBlock` of them) -> fusion -> `Orientations` -> skeleton -> `Pose`
(`bodypad.core.pose`) -> features -> `FeatureTick` -> rules -> list of `bodypad.events.InputEvent`
-> output. Stages are typed by what they take and give (`Stage`); the pipeline is the only module
that chains them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Never, Protocol, TypeVar, runtime_checkable

import numpy as np

from bodypad.core.feature_frame import FeaturesByName
from bodypad.pipeline.sensors import SensorTable
from bodypad.protocol import Decoded, Packet
from bodypad.protocol.chunk import Chunk

Vec3 = tuple[float, float, float]
T = TypeVar("T")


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
    """What the features stage hands the rules stage each tick: source time and the features, a
    `bodypad.core.feature_frame.FeatureFrame` (the rules also take any other mapping by name)."""

    t_s: float
    features: FeaturesByName


In = TypeVar("In", contravariant=True)
Out = TypeVar("Out", covariant=True)


@runtime_checkable
class Stage(Protocol[In, Out]):
    """One step of the pipeline: takes the previous stage's value (`In`), gives the next one's (`Out`)."""

    name: str

    def process(self, value: In, /) -> Out | None:
        """Transform the previous stage's value; return None when there is nothing to pass on."""
        ...

    def close(self) -> None:
        """Release what the stage holds (outputs release every held input here)."""
        ...


#: A stage of any kind, as the pipeline holds them: it chains them in order and checks nothing more.
AnyStage = Stage[Never, object]


@runtime_checkable
class BlockStage(Protocol):
    """A first stage that also takes many ticks at once (the fusion stage at full-speed replay)."""

    name: str

    def process_block(self, block: TickBlock, /) -> Sequence[object]:
        """One value (or None) per tick of `block`, equal to what `process` gives tick by tick."""
        ...


@dataclass(frozen=True, slots=True)
class FrontTick:
    """One tick as the front hands it on: the first stage's `value` (None: nothing to pass on), how many
    `chunks` it took, the seconds spent decoding (`decode_s`) and in the first stage (`first_s`), and
    whether that stage ran (`first_ran`: the tick had packets)."""

    value: object
    chunks: int
    decode_s: float
    first_s: float
    first_ran: bool


#: Control requests the pipeline carries to the stages that act on them (`Request.name`).
RECENTER = "recenter"        # the body faces forward again and the posture now is neutral (skeleton, features)
PAUSE = "pause"              # the rules pause (every held input released); RESUME, TOGGLE_PAUSE alike
RESUME = "resume"
TOGGLE_PAUSE = "toggle_pause"
HOTKEY = "hotkey"            # a profile hotkey was pressed (`Request.arg`: the key); the rules run its action


@dataclass(frozen=True, slots=True)
class Request:
    """A control request: from a stage (`Requester`, e.g. a profile's recenter action) or from outside the
    chain (`Pipeline.request`: the console's keys, desktop hotkeys). Every request takes the same route:
    after a tick the pipeline hands it to every `RequestHandler`, which acts on it at its next tick."""

    name: str
    arg: str | None = None


@runtime_checkable
class Requester(Protocol):
    """A stage that makes requests: asked after every tick."""

    def take_requests(self) -> tuple[Request, ...]: ...


@runtime_checkable
class RequestHandler(Protocol):
    """A stage that acts on requests (it ignores names it does not know)."""

    def handle_request(self, request: Request, /) -> None: ...


@dataclass(frozen=True, slots=True)
class TickValues:
    """What every stage returned this tick, by stage name, in chain order (what observers see)."""

    values: dict[str, object]

    def last(self, kind: type[T]) -> T | None:
        """The value of the latest stage that returned a `kind` (e.g. the corrected `Pose`), or None."""
        for value in reversed(self.values.values()):
            if isinstance(value, kind):
                return value
        return None


class Observer(Protocol):
    """Watches each tick's values without taking part in the chain (the viewer, the console).

    Called on the pipeline thread after the stages ran; it may make requests through the pipeline."""

    name: str

    def observe(self, tick: TickValues, /) -> None: ...


class Recorder(Protocol):
    """What the pipeline needs of a session writer (`bodypad.files.session.SessionWriter`)."""

    def write_chunk(self, chunk: Chunk) -> None: ...

    def write_event(self, t_s: float, event: dict[str, Any]) -> None: ...

    def flush_if_due(self) -> None: ...

    def close(self) -> None: ...
