"""The front of a full-speed replay in a second process: reading, decoding and fusion beside the posing.

At full speed a replay is bound by CPU, and its work splits in two at the pipeline's front/back seam
(`bodypad.pipeline.front`, `bodypad.pipeline.loop`): the front (reading the session, framing and
decoding, the sensor table, the first stage: fusion) and the stages after it (skeleton, features,
rules, outputs). With ``Pipeline(split_front=True)`` and a source that allows it (`can_split`: not
paced, folded into ticks, a first stage that takes blocks and no requests, later stages, no recorder,
Linux, a second CPU), the pipeline forks once the source is open. The child runs the `Front` and
sends, after each read, the ticks it completed (`FrontTick`s, their orientations packed column-wise by
`pack_ticks`) with the front's status; `SplitFront.read` hands the back the same ticks, so the back
runs exactly as it would beside a front in this process. The two overlap, so the later stages set the pace.

The child only reads, computes and writes to its pipe: it ignores SIGINT (the parent handles Ctrl-C
and then stops it), never runs the stages' closers (outputs are the parent's) and leaves with
``os._exit``. An exception in it reaches the parent and is raised there, so a user error keeps its
one-line message. When the parent stops early it kills the child; a child that dies is an error.
"""

from __future__ import annotations

import gc
import logging
import os
import pickle
import signal
import sys
import traceback
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, Pipe
from typing import Any

import numpy as np

from bodypad.errors import BodypadError
from bodypad.pipeline.front import Front
from bodypad.pipeline.values import AnyStage, FrontTick, Orientations, Recorder, RequestHandler

log = logging.getLogger(__name__)

#: Longest one read of the source blocks in the child (s).
READ_TIMEOUT_S = 0.02


class FrontProcessError(BodypadError):
    """The front process ended without saying why (killed, out of memory)."""


def can_split(front: Front, stages: Sequence[AnyStage], recorder: Recorder | None) -> bool:
    """Whether `front` may run in a second process: a source that is not paced, folded into ticks, a
    first stage that takes blocks and no requests, later stages to run here, no recorder, fork and a
    second CPU."""
    if front.source.realtime or not front.fold_s > 0.0 or front.block_stage is None or len(stages) < 2:
        return False
    if isinstance(stages[0], RequestHandler) or recorder is not None:
        return False
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return sys.platform.startswith("linux") and hasattr(os, "fork") and cpus >= 2


def pack_ticks(ticks: list[FrontTick]) -> tuple[Any, ...]:
    """Consecutive ticks as a few lists and one (R, 4) array, cheap to pickle; `unpack_ticks` rebuilds
    them. Values that are `Orientations` (the fusion stage's) go column-wise, anything else as it is."""
    values = [t.value for t in ticks]
    meta = [(t.chunks, t.decode_s, t.first_s, t.first_ran) for t in ticks]
    if not all(v is None or type(v) is Orientations for v in values):
        return ("values", values, meta)
    live = [v for v in values if isinstance(v, Orientations)]
    keys: list[tuple[int, ...]] = []
    prev: tuple[int, ...] = ()
    for v in live:
        k = tuple(v.quat)
        if k != prev:
            prev = k
        keys.append(prev)  # one object while the sensors stay the same: pickled once
    quat = np.array([q for v in live for q in v.quat.values()], dtype=np.float64).reshape(-1, 4)
    return ("orientations", meta, [j for j, v in enumerate(values) if v is not None], [v.t_s for v in live], keys,
            quat, [tuple(v.updated) for v in live], [v.acc_m_s2 for v in live], [v.gyr_rad_s for v in live],
            [v.earlier for v in live])


def unpack_ticks(packed: tuple[Any, ...]) -> list[FrontTick]:
    """The ticks `pack_ticks` packed: equal, with the sensors in the same order."""
    if packed[0] == "values":
        _, values, meta = packed
        return [FrontTick(v, *m) for v, m in zip(values, meta, strict=True)]
    _, meta, where, times, keys, quat, updated, acc, gyr, earlier = packed
    out: list[object] = [None] * len(meta)
    rows = list(quat)
    start = 0
    for j, t_s, k, u, a, g, e in zip(where, times, keys, updated, acc, gyr, earlier, strict=True):
        stop = start + len(k)
        out[j] = Orientations(t_s, dict(zip(k, rows[start:stop], strict=True)), frozenset(u), a, g, e)
        start = stop
    return [FrontTick(v, *m) for v, m in zip(out, meta, strict=True)]


@dataclass(frozen=True, slots=True)
class FrontMessage:
    """One read's worth of ticks (`ticks`, packed by `pack_ticks`); `status` the front's status after
    them; `final` at the end of the stream the sensor table and framer statistics, else None."""

    ticks: tuple[Any, ...]
    status: dict[str, Any]
    final: Any = None


@dataclass(frozen=True, slots=True)
class FrontFailure:
    """An exception raised in the front process, and its traceback as text."""

    error: BaseException
    trace: str


class SplitFront:
    """Forks `front` (its source already open) and reads, in this process, the ticks the child sends.

    It reads like a `Front`: `read(timeout_s)` gives the next ticks, `ended` says the stream is over,
    `status()` is the child's latest front status.
    """

    def __init__(self, front: Front) -> None:
        receiver, sender = Pipe(duplex=False)
        with warnings.catch_warnings():  # 3.12+ warns about forking with threads; the child uses none of them
            warnings.simplefilter("ignore", DeprecationWarning)
            try:
                pid = os.fork()
            except OSError:
                receiver.close()
                sender.close()
                raise
        if pid == 0:  # the child: never returns
            receiver.close()
            _child(front, sender)
        sender.close()
        self.pid = pid
        self._conn: Connection | None = receiver
        self._ended = False
        #: The child's CPU time (user + system), seconds, once it has been reaped.
        self.cpu_s: float | None = None
        self.exit_status: int | None = None
        self.front = front
        self.ended = False
        self._status: dict[str, Any] | None = None

    def read(self, timeout_s: float) -> list[FrontTick]:
        """The ticks of the child's next message (none within `timeout_s`: []). At the end of the stream
        the child's sensor table and framer counters replace this process's."""
        message = self.receive(timeout_s)
        if message is None:
            return []
        self._status = message.status
        if message.final is not None:
            self.front.sensors, self.front.framer.stats = message.final
            self.ended = True
        return unpack_ticks(message.ticks)

    def watch_connection(self) -> None:
        """Nothing to watch: a replay has no device (and the child reads it)."""

    def status(self) -> dict[str, Any]:
        """The child's front status as of its latest message (this process's own before the first)."""
        state = self._status
        if state is None:
            return self.front.status()
        # this process opened the source before the fork and closes it at shutdown, as without one
        connected = self.front.source.status().get("connected", True)
        return {**state, "transport": {**state["transport"], "connected": connected}}

    def receive(self, timeout_s: float) -> FrontMessage | None:
        """The next message, or None when none came within `timeout_s`; raises the child's exception."""
        conn = self._conn
        assert conn is not None
        if not conn.poll(timeout_s):
            return None
        try:
            data = conn.recv_bytes()
        except (EOFError, OSError):
            self._reap()
            raise FrontProcessError(
                f"the replay's reading process ended unexpectedly (exit status {self.exit_status}): "
                "run the replay again, or with tick_ms=0 to keep it in one process") from None
        message = pickle.loads(data)
        if isinstance(message, FrontFailure):
            log.debug("the front process failed:\n%s", message.trace)
            self._ended = True
            self._reap()
            raise message.error
        if message.final is not None:
            self._ended = True
        return message

    def close(self) -> None:
        """Stop the child if it still runs, reap it, close the pipe. Safe to call more than once."""
        if self._conn is None:
            return
        if not self._ended:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self._conn.close()
        self._conn = None
        self._reap()

    def _reap(self) -> None:
        if self.exit_status is not None:
            return
        try:
            _, status, usage = os.wait4(self.pid, 0)
        except ChildProcessError:
            return
        self.exit_status = os.waitstatus_to_exitcode(status)
        self.cpu_s = usage.ru_utime + usage.ru_stime


def _child(front: Front, conn: Connection) -> None:
    """The front process: run `front`, send its ticks after each read, exit without running anything else."""
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        gc.freeze()  # the parent's objects stay as they are: no collection runs their finalizers here
        while not front.ended:
            ticks = list(front.read(READ_TIMEOUT_S))
            if ticks or front.ended:
                final = (front.sensors, front.framer.stats) if front.ended else None
                message = FrontMessage(pack_ticks(ticks), front.status(), final)
                conn.send_bytes(pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL))
    except BrokenPipeError:  # the parent stopped listening
        code = 1
    except BaseException as exc:  # noqa: BLE001 - every failure goes to the parent
        code = 1
        trace = traceback.format_exc()
        try:
            data = pickle.dumps(FrontFailure(exc, trace), protocol=pickle.HIGHEST_PROTOCOL)
            pickle.loads(data)  # an exception that cannot be rebuilt from its pickle would fail in the parent
        except Exception:  # noqa: BLE001 - an exception that does not pickle still gets reported
            data = pickle.dumps(FrontFailure(RuntimeError(f"{type(exc).__name__}: {exc}"), trace))
        try:
            conn.send_bytes(data)
        except OSError:
            pass
    finally:
        os._exit(code)
