"""A profile edited into something invalid while `bodypad run` uses it: the last good version keeps running.

tests/rules/test_reload.py checks the watcher and the live engine (the message, the kept profile,
a good edit releasing everything); here it is the command a player runs: the real pipeline (fusion,
skeleton with a calibration file, features, rules, the log output), the file broken while inputs
are held, the reason printed on stderr, nothing released until the run ends, exit status 0.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

from tests.support.faults import PROFILE, aligned_calibration, write_files
from tests.support.reload import write


def test_a_broken_edit_while_running_keeps_the_last_good_profile_and_says_why(tmp_path):
    scenario, profile = write_files(tmp_path)
    calibration = aligned_calibration(tmp_path / "calibration.json")
    broken = PROFILE.replace("left_hand.raised", "left_hand.raisd")
    line_no = next(n for n, text in enumerate(broken.splitlines(), 1) if "raisd" in text)
    err_path = tmp_path / "stderr.txt"
    err_file = err_path.open("w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "bodypad", "run", f"sim://{scenario}?speed=1&mount=aligned", "--duration", "3",
         "--profile", str(profile), "--calibration", str(calibration), "--output", "log", "--quiet"],
        stdout=subprocess.PIPE, stderr=err_file, text=True)
    try:
        line = proc.stdout.readline()
        assert line, err_path.read_text()
        first = json.loads(line)  # both hands go up at 0.5 s: the first press
        assert first["op"] == "press"
        write(profile, broken, bump_ns=10**6)
        edited_at = time.monotonic()
        # the rest through the same buffered reader (communicate() would skip what readline() buffered)
        stdout = proc.stdout.read()
        proc.wait(timeout=120)
    finally:
        proc.kill()
        err_file.close()
    stderr = err_path.read_text()
    assert proc.returncode == 0, stderr
    assert time.monotonic() - edited_at > 1.0  # the run went on after the edit
    reports = [line for line in stderr.splitlines() if "keeping the last good version" in line]
    assert len(reports) == 1  # said once, with where and what (the wording is tests/rules/test_reload.py's)
    assert reports[0].startswith(f"bodypad: {profile}:{line_no}: rules[1].when.feature: ")
    assert "'left_hand.raisd'" in reports[0]
    assert reports[0].endswith(f"; keeping the last good version of {profile}")
    assert "Traceback" not in stderr
    calls = [first] + [json.loads(line) for line in stdout.splitlines()]
    ops = [(c["op"], c["target"]) for c in calls]
    # (The hands stay up until 4.0 s of source time; the run ends after 3 s.)
    # Held from the first tick with both hands up until the run ended: the broken edit released nothing
    # (a reload would have, and its rules would start disarmed). The last two lines are the shutdown.
    held: set[str] = set()
    for op, target in ops[:-2]:
        (held.add if op == "press" else held.discard)(target)
    assert held == {"mouse_left", "q"}
    assert sorted(ops[-2:]) == [("release", "mouse_left"), ("release", "q")]
