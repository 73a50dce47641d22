"""Per-sensor sequence-number bookkeeping: lost samples, duplicates, reordering, restarts.

Sequence numbers are uint16 and wrap. A forward jump of less than half the range counts the
samples in between as lost; anything else is a duplicate, a late (reordered) sample, or a restart.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from bodypad.protocol.columns import group_rows

SEQ_MODULO = 1 << 16
_HALF = SEQ_MODULO // 2
_MASK = SEQ_MODULO - 1


@dataclass(slots=True)
class SequenceStats:
    """Counters for one sensor's SAMPLE stream."""

    samples: int = 0
    gaps: int = 0
    lost: int = 0
    duplicates: int = 0
    out_of_order: int = 0
    restarts: int = 0
    last_seq: int | None = None

    def observe(self, seq: int) -> int:
        """Account for one received sequence number; return how many samples were lost before it."""
        self.samples += 1
        last = self.last_seq
        if last is None:
            self.last_seq = seq
            return 0
        step = (seq - last) % SEQ_MODULO
        if step == 1:
            self.last_seq = seq
            return 0
        if step == 0:
            self.duplicates += 1
            return 0
        if step < _HALF:
            missing = step - 1
            self.gaps += 1
            self.lost += missing
            self.last_seq = seq
            return missing
        self.out_of_order += 1
        return 0

    def observe_many(self, seqs: np.ndarray | Iterable[int]) -> int:
        """`observe` each sequence number of `seqs` in order; return the total lost before them.

        seqs: (N,) integers in 0..65535. Runs of +1 steps (mod 2^16) are counted in one go.
        """
        values = np.asarray(seqs if isinstance(seqs, np.ndarray) else list(seqs), np.int64).reshape(-1)
        n = len(values)
        if n < 2:
            return self.observe(int(values[0])) if n else 0
        breaks = np.flatnonzero((np.diff(values) & _MASK) != 1) + 1
        lost = 0
        start = 0
        for stop in [*breaks.tolist(), n]:
            lost += self._observe_run(values, start, stop)
            start = stop
        return lost

    def _observe_run(self, values: np.ndarray, start: int, stop: int) -> int:
        """`observe` values[start:stop], known to step by +1 (mod 2^16) each; the number lost."""
        first = int(values[start])
        count = stop - start
        last = self.last_seq
        if last is not None and (first - last) % SEQ_MODULO >= _HALF:
            # Late: the run stays behind last_seq (counted out of order) until it reaches it.
            behind = np.flatnonzero(((values[start:stop] - last) & _MASK) < _HALF)
            caught = count if len(behind) == 0 else int(behind[0])
            self.samples += caught
            self.out_of_order += caught
            if caught == count:
                return 0
            start += caught
            first = int(values[start])
            count -= caught
        # first is a start, a +1 step, a duplicate of last_seq or a forward gap; the rest step by +1.
        missing = self.observe(first)
        if count > 1:
            self.samples += count - 1
            self.last_seq = int(values[stop - 1])
        return missing

    def restart(self) -> None:
        """The sensor announced itself again (HELLO): its counter may start anew."""
        if self.last_seq is not None:
            self.restarts += 1
        self.last_seq = None

    def as_dict(self) -> dict[str, int]:
        return {"samples": self.samples, "gaps": self.gaps, "lost": self.lost,
                "duplicates": self.duplicates, "out_of_order": self.out_of_order,
                "restarts": self.restarts}


def observe_sequences(table: dict[int, SequenceStats], sensor_id: np.ndarray, seq: np.ndarray,
                      restarts: Iterable[tuple[int, int]] = ()) -> None:
    """Account for N samples of many sensors in stream order, as `observe` per sample would.

    sensor_id, seq: (N,) integers in stream order. restarts: ``(samples_before, sensor_id)`` for each
    HELLO, in stream order: that sensor's `restart` comes after the first `samples_before` samples.
    A sensor's `SequenceStats` joins `table` at its first sample, as in the framer.
    """
    if len(seq) < _LOOP_BELOW:
        _observe_each(table, sensor_id, seq, restarts)
        return
    hellos: dict[int, list[int]] = {}
    for before, sid in restarts:
        hellos.setdefault(sid, []).append(before)
    order, groups = group_rows(sensor_id)
    if groups:
        ordered = np.asarray(seq, np.int64)[order]
        # a run is a stretch of one sensor's samples stepping by +1: its bounds, in sorted positions
        bounds = [0, *(np.flatnonzero((np.diff(ordered) & _MASK) != 1) + 1).tolist()]
        for sid, start, stop in groups:
            cuts = [start, *bounds[bisect_right(bounds, start):bisect_left(bounds, stop)]]
            restarts_at: list[int] = []
            if sid in hellos:
                restarts_at = (np.searchsorted(order[start:stop], hellos.pop(sid)) + start).tolist()
                cuts = sorted({*cuts, *restarts_at})
            stats = table.get(sid)
            pending = 0
            for index, run_start in enumerate(cuts):
                while pending < len(restarts_at) and restarts_at[pending] <= run_start:
                    if stats is not None:
                        stats.restart()
                    pending += 1
                run_stop = cuts[index + 1] if index + 1 < len(cuts) else stop
                if run_stop > run_start:
                    if stats is None:
                        stats = table[sid] = SequenceStats()
                    stats._observe_run(ordered, run_start, run_stop)
            if stats is not None:
                for _ in restarts_at[pending:]:
                    stats.restart()
    for sid, befores in hellos.items():  # HELLOs of sensors without samples here
        stats = table.get(sid)
        if stats is not None:
            for _ in befores:
                stats.restart()


#: Below this many samples a plain loop is faster than grouping by sensor.
_LOOP_BELOW = 256


def _observe_each(table: dict[int, SequenceStats], sensor_id: np.ndarray, seq: np.ndarray,
                  restarts: Iterable[tuple[int, int]]) -> None:
    """`observe_sequences` one sample at a time."""
    sids = np.asarray(sensor_id).tolist()
    seqs = np.asarray(seq).tolist()
    get = table.get
    done = 0
    for before, restart_sid in [*restarts, (len(sids), None)]:
        for sid, value in zip(sids[done:before], seqs[done:before], strict=True):
            stats = get(sid)
            if stats is None:
                stats = table[sid] = SequenceStats()
            last = stats.last_seq
            if last is not None and (value - last) & _MASK == 1:  # the usual case, inline
                stats.samples += 1
                stats.last_seq = value
            else:
                stats.observe(value)
        done = max(done, before)
        if restart_sid is not None:
            stats = get(restart_sid)
            if stats is not None:
                stats.restart()
