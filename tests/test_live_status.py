"""The run as a person sees it: the live panel in a real pseudo-terminal, the keys, plain lines in a pipe,
and the first-run checks (`bodypad.cli.console`, `bodypad.cli.doctor`, `bodypad.cli.terminal_keys`)."""

import json
import os
import re
import select
import socket
import struct
import subprocess
import sys
import termios
import threading
import time

import numpy as np
import pytest

from bodypad.cli.doctor import SensorChecks
from bodypad.cli.status_format import status_panel
from bodypad.core.calibration import Calibration, SensorCalibration
from bodypad.files.body_config import DEFAULT_BODY
from bodypad.files.calibration import save_calibration

BODYPAD = [sys.executable, "-m", "bodypad"]
HOLD_PROFILE = """\
bodypad_profile: 1
name: hold-test
rules:
  - name: hold_w
    when:
      or:
        - {feature: torso.lean_roll_deg, above: 10}
        - {feature: torso.lean_roll_deg, below: -10}
    mode: hold
    do: {key: w}
"""
LEAN_SCENARIO = """\
name: lean
description: stand, then lean left and stay there
steps:
  - {action: idle, duration_s: 1.5}
  - {action: lean, direction: left, angle_deg: 20, duration_s: .inf}
"""


@pytest.fixture
def lean_run(tmp_path):
    """Arguments of a run whose simulated player leans left after 1.5 s and stays leaning, with a profile
    that holds w while leaning and the calibration of boards mounted aligned with their segments."""
    profile = tmp_path / "hold.yaml"
    profile.write_text(HOLD_PROFILE)
    scenario = tmp_path / "lean.yaml"
    scenario.write_text(LEAN_SCENARIO)
    cal = Calibration({sid: SensorCalibration(seg, np.array([1.0, 0, 0, 0]), 0.0, True, 0.0, 0.0)
                       for sid, seg in DEFAULT_BODY.segment_by_sensor.items()}, 0.0, 0.0)
    return ["run", f"sim://{scenario}?mount=aligned", "--profile", str(profile), "--calibration",
            str(save_calibration(cal, tmp_path / "cal.json"))]


class Screen:
    """The few terminal controls bodypad uses, applied to text: CR, LF, CSI n F (up n lines), CSI J, CSI K."""

    def __init__(self):
        self.rows = [""]
        self.row = self.col = 0

    def feed(self, text):
        for token in re.findall(r"\x1b\[(\d*)([A-Za-z])|(\r)|(\n)|([^\x1b\r\n]+)", text):
            count, command, cr, lf, chars = token
            if command == "F":
                self.row, self.col = max(self.row - int(count or 1), 0), 0
            elif command == "K":
                self.rows[self.row] = self.rows[self.row][:self.col]
            elif command == "J":
                self.rows[self.row] = self.rows[self.row][:self.col]
                del self.rows[self.row + 1:]
            elif cr:
                self.col = 0
            elif lf:
                self.row += 1
                self.col = 0
                if self.row == len(self.rows):
                    self.rows.append("")
            elif chars:
                line = self.rows[self.row].ljust(self.col)
                self.rows[self.row] = line[:self.col] + chars + line[self.col + len(chars):]
                self.col += len(chars)

    def text(self):
        return "\n".join(self.rows)


def _own_terminal():
    """In the child: a new session whose controlling terminal is stdin's pty, so Ctrl-C sends SIGINT to it."""
    import fcntl

    os.setsid()
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)


class PtyRun:
    """`bodypad ARGS` with stdin, stdout and stderr on one pseudo-terminal (as in a terminal window)."""

    def __init__(self, *args, cols=140, rows=50):
        self.master, self.slave = os.openpty()
        import fcntl

        fcntl.ioctl(self.slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, cols, 0, 0))
        self.before = termios.tcgetattr(self.slave)
        self.proc = subprocess.Popen([*BODYPAD, *args], stdin=self.slave, stdout=self.slave, stderr=self.slave,
                                     preexec_fn=_own_terminal)
        self.raw = ""
        self.screen = Screen()

    def pump(self, timeout=0.1):
        ready, _, _ = select.select([self.master], [], [], timeout)
        if ready:
            try:
                data = os.read(self.master, 65536).decode("utf-8", "replace")
            except OSError:
                return
            self.raw += data
            self.screen.feed(data)

    def wait_for(self, predicate, timeout=40.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate(self.screen.text()):
                return True
            self.pump()
        raise AssertionError(f"timed out; screen now:\n{self.screen.text()[-3000:]}")

    def key(self, char):
        os.write(self.master, char.encode())

    def finish(self, timeout=20.0):
        deadline = time.monotonic() + timeout
        while self.proc.poll() is None and time.monotonic() < deadline:
            self.pump()
        for _ in range(5):
            self.pump(0.05)
        return self.proc.wait(timeout=1)

    def close(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        os.close(self.master)
        os.close(self.slave)


def _panel_headers(text):
    return [line for line in text.splitlines() if line.startswith("bodypad  sim:")]


def _lines_above_panel(text):
    lines = text.splitlines()
    headers = [i for i, line in enumerate(lines) if line.startswith("bodypad  sim:")]
    return lines[:headers[-1]] if headers else lines


def test_live_panel_updates_in_place_and_keys_pause_recenter_quit(lean_run):
    run = PtyRun(*lean_run, "--output", "log")
    try:
        run.wait_for(lambda s: "holding: w" in s)
        mode = termios.tcgetattr(run.slave)
        assert not mode[3] & termios.ICANON and not mode[3] & termios.ECHO, "keys are read one by one, unechoed"
        assert mode[3] & termios.ISIG, "Ctrl-C still interrupts"
        run.wait_for(lambda s: len(run.raw.split("bodypad  sim:")) > 3)  # redrawn more than twice...
        assert len(_panel_headers(run.screen.text())) == 1  # ...in the same place: one panel on the screen
        screen = run.screen.text()
        assert "sensors 10/10 live" in screen and "profile hold-test" in screen and "output log" in screen
        row = r"^\s+8\s+left_shin\s+\d+ Hz\s+0\s+0\s+99%\s+-53 dBm\s+(ok|keep still: measuring gyro bias)$"
        assert re.search(row, screen, re.M), screen
        assert "latency p50" in screen and "keys: r recenter" in screen

        run.key("p")
        run.wait_for(lambda s: "PAUSED" in s and "rules paused" in s)
        run.wait_for(lambda s: '"op": "release", "target": "w"' in s)  # the pause let go of w at once
        run.key("r")
        run.wait_for(lambda s: "recentered" in s)
        run.key("p")
        run.wait_for(lambda s: "rules resumed" in s and "PAUSED" not in s)
        # The JSON lines above the panel are whole: the panel never wrote into them. After the pause the rule
        # is disarmed: the player still leans, and w comes back only after standing straight and leaning again.
        events = [json.loads(line) for line in _lines_above_panel(run.screen.text()) if line.startswith("{")]
        assert [e["op"] for e in events] == ["press", "release"]
        assert len(_panel_headers(run.screen.text())) == 1

        run.key("q")
        assert run.finish() == 0
        screen = run.screen.text()
        assert "run ended (quit)" in screen
        assert not _panel_headers(screen), "the panel is removed at the end; the summary follows"
        assert termios.tcgetattr(run.slave) == run.before, "the terminal is left as it was found"
    finally:
        run.close()


def test_ctrl_c_on_a_terminal_stops_cleanly_and_restores_the_terminal(lean_run):
    run = PtyRun(*lean_run)
    try:
        run.wait_for(lambda s: "holding: w" in s)
        run.key("\x03")  # the terminal turns Ctrl-C into SIGINT (ISIG stays on)
        assert run.finish() == 0
        screen = run.screen.text()
        assert "run ended (interrupted)" in screen
        assert '"op": "release", "target": "w"' in screen
        assert termios.tcgetattr(run.slave) == run.before
    finally:
        run.close()


def test_without_a_terminal_status_is_plain_lines_and_stdout_only_json(lean_run):
    out = subprocess.run([*BODYPAD, *lean_run, "--duration", "3"], capture_output=True, text=True, timeout=60,
                         stdin=subprocess.DEVNULL)
    assert out.returncode == 0, out.stderr
    assert "\x1b" not in out.stderr and "\x1b" not in out.stdout
    status = [line for line in out.stderr.splitlines() if line.startswith("[")]
    assert len(status) >= 2
    assert all("sensors 10/10 live" in line for line in status)
    assert "profile hold-test: holding w" in status[-1]
    assert "keys:" not in out.stderr
    events = [json.loads(line) for line in out.stdout.splitlines()]
    assert [(e["op"], e["target"]) for e in events] == [("press", "w"), ("release", "w")]


def test_a_sensor_of_the_body_that_never_sends_is_named_once():
    out = subprocess.run([*BODYPAD, "run", "sim://still?sensors=8", "--profile", "fps", "--duration", "7"],
                         capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert out.returncode == 0, out.stderr
    warnings = [line for line in out.stderr.splitlines() if line.startswith("bodypad: warning:")]
    assert warnings == [
        "bodypad: warning: no frames from left_shin (id 8) after 5 s: check it is powered and paired",
        "bodypad: warning: no frames from right_shin (id 9) after 5 s: check it is powered and paired",
    ]


def _free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_doctor_names_the_sensor_that_never_sent_hello_and_the_ones_never_heard():
    from bodypad.protocol import Hello, Sample
    from bodypad.protocol.framing import encode_packet

    port = _free_udp_port()
    proc = subprocess.Popen([*BODYPAD, "doctor", f"udp://127.0.0.1:{port}", "--listen", "4", "--output", "log"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    stop = threading.Event()

    def send():
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            seq = 0
            while not stop.is_set():
                frames = b"".join(encode_packet(Sample(sid, seq & 0xFFFF, seq * 10_000, (0, 0, 2048), (0, 0, 0)))
                                  for sid in (0, 3))
                if seq % 100 == 0:
                    frames = encode_packet(Hello(0, 1, 16, 2000, 0, 100, (1, 0, 0), 7)) + frames
                s.sendto(frames, ("127.0.0.1", port))
                seq += 1
                time.sleep(0.01)

    sender = threading.Thread(target=send, daemon=True)
    sender.start()
    try:
        out, err = proc.communicate(timeout=40)
    finally:
        stop.set()
        sender.join()
    assert proc.returncode == 1, out + err
    lines = out.splitlines()
    assert any(line.startswith("ok       output log") for line in lines)
    assert any(line.startswith("ok       sensor chest (id 0)") for line in lines), out
    hello = [line for line in lines if "never sent HELLO" in line]
    assert len(hello) == 1 and hello[0].startswith("PROBLEM") and "right_upper_arm (id 3)" in hello[0]
    missing = [line for line in lines if "no frames from" in line]
    assert [re.search(r"\(id (\d+)\)", line).group(1) for line in missing] == ["1", "2", "4", "5", "6", "7", "8", "9"]
    assert lines[-1] == f"{len(lines) - 1 - 9} ok, 9 problems"


def test_doctor_explains_each_output_that_cannot_work_here():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "PYNPUT_BACKEND")}
    wayland = subprocess.run([*BODYPAD, "doctor", "--output", "pynput"], capture_output=True, text=True, timeout=30,
                             env={**env, "WAYLAND_DISPLAY": "wayland-0"})
    assert wayland.returncode == 1
    assert wayland.stdout.startswith("PROBLEM  output pynput:") and "use --output uinput" in wayland.stdout
    headless = subprocess.run([*BODYPAD, "doctor", "--output", "pynput"], capture_output=True, text=True, timeout=30,
                              env=env)
    assert "DISPLAY is not set" in headless.stdout.splitlines()[0]
    uinput = subprocess.run([*BODYPAD, "doctor", "--output", "uinput"], capture_output=True, text=True, timeout=30)
    first = uinput.stdout.splitlines()[0]
    if not os.path.exists("/dev/uinput"):
        assert uinput.returncode == 1 and "modprobe uinput" in first
    elif not os.access("/dev/uinput", os.W_OK):
        assert uinput.returncode == 1 and "packaging/udev/60-bodypad-uinput.rules" in first and "input group" in first
    else:
        assert uinput.returncode == 0 and first.startswith("ok")
    fine = subprocess.run([*BODYPAD, "doctor", "--output", "log"], capture_output=True, text=True, timeout=30)
    assert fine.returncode == 0 and fine.stdout.splitlines()[-1] == "2 ok, 0 problems"
    assert "Traceback" not in wayland.stderr + headless.stderr + uinput.stderr + fine.stderr


def _status(rows, t_s=1.0):
    return {"source": "sim://x", "transport": {}, "t_s": t_s, "sensors": rows, "framer": dict.fromkeys(
        ("crc_errors", "cobs_errors", "length_errors", "version_errors", "unknown_types", "oversize"), 0),
        "latency": {"decode": {"p50_ms": 0.1, "p99_ms": 0.2}}, "stages": {}}


def _row(sid, configured=True, samples=100):
    return {"sensor_id": sid, "name": None, "configured": configured, "samples": samples, "stale": False,
            "rate_hz": 100.0, "lost": 0, "device_dropped": None, "battery_pct": None, "rssi_dbm": None}


def test_sensor_checks_wait_before_naming_a_problem_and_drop_it_once_fixed():
    checks = SensorChecks({0: "chest", 1: "head"}, hello_after_s=3.0, missing_after_s=5.0, clock=lambda: 0.0)
    assert checks.update(_status([_row(0, configured=False)]), now_s=1.0) == []
    assert checks.update(_status([_row(0, configured=False)]), now_s=3.9) == []
    late = checks.update(_status([_row(0, configured=False)]), now_s=4.1)
    assert len(late) == 1 and "chest (id 0)" in late[0] and "never sent HELLO" in late[0]
    missing = checks.update(_status([_row(0)]), now_s=5.0)
    assert missing == ["no frames from head (id 1) after 5 s: check it is powered and paired"]
    assert checks.update(_status([_row(0), _row(1)]), now_s=6.0) == []
    assert "no frames from any sensor" in SensorChecks({0: "chest"}, clock=lambda: 0.0).update(_status([]), 9.0)[0]


def test_panel_lines_fit_the_terminal_width():
    lines = status_panel(_status([_row(i) for i in range(3)]), problems=["x" * 300], width=60)
    assert all(len(line) <= 60 for line in lines)
    assert lines[-1].endswith("…")


def test_long_offline_work_shows_its_step_on_a_terminal_and_nothing_in_a_pipe(tmp_path):
    session = tmp_path / "s.bpr"
    recorded = subprocess.run([*BODYPAD, "record", "sim://still?sensors=3&speed=max&duration_s=8", "-o", str(session),
                               "--quiet"], capture_output=True, text=True, timeout=60)
    assert recorded.returncode == 0, recorded.stderr
    run = PtyRun("export", str(session), "--csv", str(tmp_path / "a.csv"))
    try:
        assert run.finish(timeout=60) == 0
    finally:
        run.close()
    assert "[1/2] posing s.bpr (fusion, skeleton)" in run.raw and re.search(r"\d\.\d s", run.raw)
    shown = [int(p) for p in re.findall(r"\[#*-*\] +(\d+)%", run.raw)]  # posing reports how far it is
    assert shown and shown == sorted(shown) and shown[-1] > 50, shown
    assert "[2/2] writing a.csv" in run.raw
    screen = [line for line in run.screen.text().splitlines() if line.strip()]
    assert len(screen) == 1 and screen[0].startswith(f"wrote {tmp_path / 'a.csv'}: "), screen  # progress erased
    piped = subprocess.run([*BODYPAD, "export", str(session), "--csv", str(tmp_path / "b.csv")], capture_output=True,
                           text=True, timeout=60)
    assert piped.returncode == 0 and piped.stderr == "" and piped.stdout.startswith("wrote ")
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()


def test_calibrate_on_a_terminal_counts_down_in_place_one_line_per_step(tmp_path):
    out = tmp_path / "cal.json"
    run = PtyRun("calibrate", "sim://calibration?rate_hz=100", "-o", str(out))  # a live source, at real time
    try:
        assert run.finish(timeout=120) == 0
    finally:
        run.close()
    for second in (3, 2, 1):
        assert f"N-pose in {second} s" in run.raw
    assert re.search(r"hold still in the N-pose \(1\.\d s\)", run.raw)
    screen = [line for line in run.screen.text().splitlines() if line.strip()]
    # each step's instruction stays; below it one line, rewritten in place, follows the step's progress
    assert screen[0].startswith("calibrating from sim://calibration")
    assert screen[1] == "[step 1/3, get ready] N-pose in 3 s: stand upright facing forward, arms straight down"
    assert screen[2] == "    N-pose in 0 s: stand upright facing forward, arms straight down"
    assert screen[3] == "[step 2/3, N-pose] hold still in the N-pose"
    assert screen[4] == "    hold still in the N-pose (0.0 s)"
    assert screen[5].startswith("[step 3/3, move] N-pose captured; now raise both arms sideways to a T-pose")
    assert screen[6] == "    heading resolved; stand still to finish"
    assert screen[7:] == ["[done] calibrated", f"calibration written to {out} (10 sensors)"]


def test_key_reader_restores_the_terminal_when_the_run_fails():
    from bodypad.cli.terminal_keys import KeyReader

    master, slave = os.openpty()
    try:
        before = termios.tcgetattr(slave)
        keys = []
        got = threading.Event()

        def on_key(char):
            keys.append(char)
            got.set()

        with pytest.raises(RuntimeError), KeyReader(on_key, fd=slave) as reader:
            assert reader.enabled
            assert not termios.tcgetattr(slave)[3] & termios.ICANON
            os.write(master, b"p")
            assert got.wait(5)
            raise RuntimeError("a stage failed")
        assert keys == ["p"]
        assert termios.tcgetattr(slave) == before
        with open(os.devnull) as not_a_terminal:
            quiet = KeyReader(on_key, fd=not_a_terminal.fileno())
            with quiet:
                assert not quiet.enabled
    finally:
        os.close(master)
        os.close(slave)
