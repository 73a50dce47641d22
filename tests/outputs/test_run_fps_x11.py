"""`bodypad run` with the FPS profile into a real X server: what the pipeline decided is what X saw.

A short scenario (the calibration routine, marching on the spot, a lean to the left, the right hand
raised) runs through the real command twice at full speed (one tick per sample: the same events
both times): once with the dry-run `log` output, which is the oracle, and once with `pynput` into
Xvfb while a separate X client records every key, button and pointer event.
"""

import json
import os
import subprocess
import sys

from tests.support.x11 import POINTER_START

SCENARIO = """name: e2e-fps
prelude: calibration
steps:
  - {action: idle, duration_s: 2}
  - {action: walk_in_place, cadence_spm: 110, duration_s: 4}
  - {action: idle, duration_s: 2}
  - {action: lean, direction: left, angle_deg: 9, duration_s: 2}
  - {action: idle, duration_s: 1.5}
  - {action: raise_hand, hand: right, duration_s: 1.5, blend_s: 0.45}
  - {action: idle, duration_s: .inf}
"""
#: Profile key names -> the X keysym names the client prints; mouse buttons -> X button numbers.
X_KEYS = {"w": "w", "shift": "Shift_L", "ctrl": "Control_L", "space": "space", "r": "r"}
X_BUTTONS = {"mouse_left": 1, "mouse_middle": 2, "mouse_right": 3}


def run_fps(scenario, output, env=None):
    url = f"sim://{scenario}?speed=max&duration_s=33"
    out = subprocess.run([sys.executable, "-m", "bodypad", "run", url, "--profile", "fps", "--output", output,
                          "--quiet"], capture_output=True, text=True, timeout=180, env=env)
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr
    return out.stdout


def as_x_lines(event):
    target, op = event["target"], event["op"]
    if target in X_BUTTONS:
        names = [f"ButtonPress {X_BUTTONS[target]}", f"ButtonRelease {X_BUTTONS[target]}"]
    else:
        names = [f"KeyPress {X_KEYS[target]}", f"KeyRelease {X_KEYS[target]}"]
    return {"press": names[:1], "release": names[1:], "tap": names}[op]


def test_the_fps_profile_run_sends_exactly_its_events_to_a_real_x_server(tmp_path, x_observer, x_display):
    scenario = tmp_path / "e2e-fps.yaml"
    scenario.write_text(SCENARIO)
    decided = [json.loads(line) for line in run_fps(scenario, "log").splitlines()]
    expected = [line for e in decided if e["op"] in ("press", "release", "tap") for line in as_x_lines(e)]
    dx = sum(e["dx_px"] for e in decided if e["op"] == "move")
    dy = sum(e["dy_px"] for e in decided if e["op"] == "move")
    # the scenario really exercises walking, turning and firing
    assert expected[:2] == ["KeyPress w", "KeyRelease w"] and "ButtonPress 1" in expected and dx < -100

    assert run_fps(scenario, "pynput", env={**os.environ, "DISPLAY": x_display}) == ""  # events went to X
    seen = x_observer.collect(quiet_s=0.5)
    assert [line for line in seen if not line.startswith("MotionNotify")] == expected
    motions = [line.split() for line in seen if line.startswith("MotionNotify")]
    x, y = int(motions[-1][1]), int(motions[-1][2])
    assert (x, y) == (POINTER_START[0] + dx, POINTER_START[1] + dy)  # every relative move arrived, none lost
