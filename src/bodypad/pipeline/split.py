"""The front of a full-speed replay in a second process: reading, decoding and fusion beside the posing.

At full speed a replay is bound by CPU, and its work splits in two: the front (reading the session,
framing and decoding, the sensor table, the first stage: fusion) and the stages after it (skeleton,
features, rules, outputs). With ``Pipeline(split_front=True)`` and a source that allows it
(`Pipeline._can_split`: not paced, folded into ticks, no recorder, Linux, a second CPU), the
pipeline forks once the source is open. The child runs `Pipeline.run_front` on its copy and sends,
after each read, the ticks it completed (the first stage's values, packed by its ``pack_values`` when
it has one) with the front's status; this process runs the later stages on them in order, exactly
as it would have run them itself. The two overlap, so the later stages set the pace.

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
import traceback
import warnings
from dataclasses import dataclass
from multiprocessing.connection import Connection, Pipe
from typing import Any

from bodypad.errors import BodypadError

log = logging.getLogger(__name__)


class FrontProcessError(BodypadError):
    """The front process ended without saying why (killed, out of memory)."""


@dataclass(frozen=True, slots=True)
class FrontMessage:
    """One read's worth of ticks: `values` (packed) and per tick ``(chunks, decode_s, first_s, first_ran)``
    in `ticks`; `status` the front's status after them; `final` at the end of the stream the sensor
    table and framer statistics, else None."""

    values: Any
    ticks: list[tuple[int, float, float, bool]]
    status: dict[str, Any]
    final: Any = None


@dataclass(frozen=True, slots=True)
class FrontFailure:
    """An exception raised in the front process, and its traceback as text."""

    error: BaseException
    trace: str


class FrontProcess:
    """Forks the front of `pipeline` (its source already open) and receives what it sends."""

    def __init__(self, pipeline: Any) -> None:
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
            _child(pipeline, sender)
        sender.close()
        self.pid = pid
        self._conn: Connection | None = receiver
        self._ended = False
        #: The child's CPU time (user + system), seconds, once it has been reaped.
        self.cpu_s: float | None = None
        self.exit_status: int | None = None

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


def _child(pipeline: Any, conn: Connection) -> None:
    """The front process: run the pipeline's front, send its ticks, exit without running anything else."""
    code = 0
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        gc.freeze()  # the parent's objects stay as they are: no collection runs their finalizers here
        first = pipeline.stages[0]
        pack = getattr(first, "pack_values", None)

        def send(ticks: list[tuple[Any, int, float, float, bool]], status: dict[str, Any], final: Any) -> None:
            values = [t[0] for t in ticks]
            message = FrontMessage(pack(values) if pack is not None else values, [t[1:] for t in ticks],
                                   status, final)
            conn.send_bytes(pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL))

        pipeline.run_front(send)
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
