"""The command line as a user runs it: real subprocesses, real signals, one-line errors."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

BODYPAD = [sys.executable, "-m", "bodypad"]


def bodypad(*args, timeout=30):
    return subprocess.run([*BODYPAD, *args], capture_output=True, text=True, timeout=timeout)


def test_version_and_help():
    from bodypad import __version__

    out = bodypad("--version")
    assert out.returncode == 0 and out.stdout.strip() == f"bodypad {__version__}"
    helped = bodypad("--help")
    assert helped.returncode == 0
    for command in ("run", "record", "ports"):
        assert command in helped.stdout
    assert "--duration" in bodypad("run", "--help").stdout


def test_console_script_is_installed():
    script = os.path.join(os.path.dirname(sys.executable), "bodypad")
    out = subprocess.run([script, "--version"], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0 and out.stdout.startswith("bodypad ")


def test_run_with_duration_writes_a_summary(tmp_path):
    summary_path = tmp_path / "summary.json"
    out = bodypad("run", "sim://still?sensors=3", "--duration", "1.2", "--summary", str(summary_path))
    assert out.returncode == 0, out.stderr
    summary = json.loads(summary_path.read_text())
    assert summary["reason"] == "duration"
    assert len(summary["sensors"]) == 3
    assert all(s["samples"] > 150 for s in summary["sensors"])
    assert "sensors 3/3 live" in out.stderr
    assert "run ended (duration)" in out.stderr


@pytest.mark.parametrize("args,needle", [
    (["run", "nonsense"], "is not a URL"),
    (["run", "ftp://x"], "unknown source scheme"),
    (["run", "sim://still?bogus=1"], "unknown option 'bogus'"),
    (["run", "sim://still", "--duration", "-1"], "must be more than 0"),
    (["run", "sim://still", "--duration", "soon"], "takes seconds"),
    (["run"], "required: SOURCE_URL"),
    (["frobnicate"], "invalid choice"),
])
def test_user_errors_are_one_line_without_traceback(args, needle):
    out = bodypad(*args)
    assert out.returncode != 0
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert needle in lines[0]
    assert "Traceback" not in out.stderr


@pytest.mark.parametrize("sig,reason", [(signal.SIGTERM, "terminated"), (signal.SIGINT, "interrupted")])
def test_signals_stop_the_run_cleanly(tmp_path, sig, reason):
    summary_path = tmp_path / "summary.json"
    proc = subprocess.Popen([*BODYPAD, "run", "sim://still?sensors=2", "--summary", str(summary_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 20
        line = ""
        while "sensors 2/2 live" not in line and time.monotonic() < deadline:
            line = proc.stderr.readline()
        assert "sensors 2/2 live" in line
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=10)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert json.loads(summary_path.read_text())["reason"] == reason
    assert "Traceback" not in err


def test_verbose_flag_enables_debug_logging():
    out = bodypad("-v", "run", "sim://still?sensors=1", "--duration", "0.3", "--quiet")
    assert out.returncode == 0
    assert "sensors 1/1 live" not in out.stderr
    assert "bodypad: DEBUG: source open: sim://still?sensors=1" in out.stderr
    assert "run ended (duration)" in out.stderr
    quiet = bodypad("run", "sim://still?sensors=1", "--duration", "0.3", "--quiet")
    assert "DEBUG" not in quiet.stderr


def test_record_then_replay_reproduces_the_session(tmp_path):
    from bodypad.files.session import read_session

    session = tmp_path / "s.bpr"
    rec_summary, play_summary = tmp_path / "rec.json", tmp_path / "play.json"
    out = bodypad("record", "sim://still?sensors=4&loss=0.02", "-o", str(session), "--duration", "1.5",
                  "--summary", str(rec_summary), "--quiet")
    assert out.returncode == 0, out.stderr
    recorded = read_session(session)
    assert recorded.metadata["source_url"] == "sim://still?sensors=4&loss=0.02"
    assert recorded.truncated_bytes == 0
    again = bodypad("record", "sim://still", "-o", str(session), "--duration", "0.2")
    assert again.returncode != 0 and "--overwrite" in again.stderr and len(again.stderr.splitlines()) == 1

    out = bodypad("run", "replay://" + str(session) + "?speed=max", "--summary", str(play_summary), "--quiet")
    assert out.returncode == 0, out.stderr
    rec, play = json.loads(rec_summary.read_text()), json.loads(play_summary.read_text())
    assert play["reason"] == "end of stream"
    assert play["framer"] == rec["framer"]
    strip = ("rate_hz", "stale", "battery_pct", "battery_mv", "rssi_dbm")
    assert [{k: v for k, v in s.items() if k not in strip} for s in play["sensors"]] == \
           [{k: v for k, v in s.items() if k not in strip} for s in rec["sensors"]]
    assert sum(s["lost"] for s in play["sensors"]) > 0


def test_recorder_killed_with_sigkill_leaves_a_readable_session(tmp_path):
    from bodypad.files.session import read_session
    from bodypad.protocol import Framer

    session = tmp_path / "killed.bpr"
    proc = subprocess.Popen([*BODYPAD, "record", "sim://still?sensors=10", "-o", str(session)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 20
        while "sensors 10/10 live" not in proc.stderr.readline() and time.monotonic() < deadline:
            pass
        time.sleep(0.37)
        proc.kill()
        proc.wait(timeout=10)
    finally:
        proc.kill()
    recorded = read_session(session)
    chunks = list(recorded.chunks())
    framer = Framer()
    packets = [p for c in chunks for p in framer.feed(c.data)]
    # ~1.4 s were simulated before the kill; at most the last ~100 ms may be missing
    assert chunks[-1].t_s > 1.2
    assert framer.stats.frames_bad == 0 and len(packets) > 2000


def test_validate_exits_0_for_the_shipped_profiles_and_1_with_one_line_per_error(tmp_path):
    from pathlib import Path

    profiles = sorted(str(p) for p in (Path(__file__).resolve().parents[1] / "profiles").glob("*.yaml"))
    assert len(profiles) == 3
    good = bodypad("validate", *profiles)
    assert good.returncode == 0, good.stderr
    assert good.stdout.count(": valid") == 3
    broken = tmp_path / "broken.yaml"
    broken.write_text("bodypad_profile: 1\nrules:\n  - name: fire\n    when: {feature: right_hand.raisd, above: 1}\n"
                      "    do: {key: space}\n")
    bad = bodypad("validate", str(broken), *profiles)
    assert bad.returncode == 1
    errors = [line for line in bad.stderr.splitlines() if str(broken) in line]
    assert len(errors) == 1 and "rules[0].when.feature" in errors[0] and "right_hand.raised" in errors[0]
    assert "Traceback" not in bad.stderr


def test_demo_opens_the_viewer_and_plays_in_real_time():
    import re
    import urllib.request

    proc = subprocess.Popen([*BODYPAD, "demo", "slides", "--port", "0", "--duration", "4"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    try:
        intro = proc.stderr.readline()
        url_line = proc.stderr.readline()
        match = re.search(r"viewer on (http://127\.0\.0\.1:\d+/)", url_line)
        assert match, intro + url_line
        with urllib.request.urlopen(match.group(1), timeout=10) as page:
            assert page.status == 200 and b"<html" in page.read().lower()
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert intro.startswith("bodypad demo slides: a simulated player (slides-demo") and "powerpoint profile" in intro
    ended = re.search(r"run ended \(duration\) after ([\d.]+) s wall, ([\d.]+) s of source time", err)
    assert ended and abs(float(ended.group(1)) - float(ended.group(2))) < 0.5  # real time: a person can watch
