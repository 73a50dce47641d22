"""Per-sensor sequence-number bookkeeping: lost samples, duplicates, reordering, restarts.

Sequence numbers are uint16 and wrap. A forward jump of less than half the range counts the
samples in between as lost; anything else is a duplicate, a late (reordered) sample, or a restart.
"""

from __future__ import annotations

from dataclasses import dataclass

SEQ_MODULO = 1 << 16
_HALF = SEQ_MODULO // 2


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

    def restart(self) -> None:
        """The sensor announced itself again (HELLO): its counter may start anew."""
        if self.last_seq is not None:
            self.restarts += 1
        self.last_seq = None

    def as_dict(self) -> dict[str, int]:
        return {"samples": self.samples, "gaps": self.gaps, "lost": self.lost,
                "duplicates": self.duplicates, "out_of_order": self.out_of_order,
                "restarts": self.restarts}
