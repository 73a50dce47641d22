"""The page in a real browser (headless Debian Chromium driven by Playwright, TESTING.md "The viewer").

A real pipeline runs `sim://fps-demo` in real time; a test stage turns the simulator's ground truth
into Poses (standing in for the skeleton stage), the ViewerFeed publishes them, and the page's own
record of what it drew is read back and compared with the pipeline's pose at the same frame.
"""

import json
import time

import numpy as np
import pytest

from bodypad.core.skeleton import SEGMENT_INDEX
from bodypad.pipeline import Pipeline
from bodypad.transports import open_source
from bodypad.viewer import ViewerFeed, ViewerServer
from tests.support.viewer import COLOURS, PipelineThread, TruthPoseStage, browser_page, chromium_available

pytest.importorskip("playwright.sync_api", reason="pip install playwright (drives /usr/bin/chromium)")
pytestmark = pytest.mark.skipif(not chromium_available(),
                                reason="needs headless Chromium: apt-get install chromium chromium-driver")

STALE, ROM = "left_shin", "right_forearm"
RULES = {"profile": "fps", "layer": "default", "paused": False, "held": ["key:w"],
         "rules": [{"name": "walk", "target": "key:w", "armed": True, "firing": True, "held": ["key:w"]},
                   {"name": "fire", "target": "mouse:left", "armed": True, "firing": False, "held": []}]}


@pytest.fixture
def live():
    """(server, truth stage, viewer stage) with the pipeline running in real time in a thread."""
    source = open_source("sim://fps-demo")
    truth = TruthPoseStage(source.simulation, stale=[STALE], rom=[ROM])
    with ViewerServer(port=0) as server:
        viewer = ViewerFeed(server)
        viewer.publish(rules=RULES, features={"torso.lean_roll_deg": (12.0, True)},
                       thresholds={"torso.lean_roll_deg": [15.0]},
                       calibration={"text": "stand still, arms by your sides", "pose": "N-pose", "countdown_s": 3})
        pipeline = Pipeline(source, [truth], observers=[viewer])
        viewer.attach(pipeline)
        with PipelineThread(pipeline):
            yield server, truth, viewer


def wait_drawn(page, after_id=0, timeout_ms=10000):
    page.wait_for_function(f"window.bodypad && window.bodypad.lastDrawn && window.bodypad.lastDrawn.id > {after_id}",
                           timeout=timeout_ms)


def test_page_draws_the_pipeline_joints_and_rule_states(live):
    server, truth, _ = live
    with browser_page() as page:
        page.goto(server.url)
        wait_drawn(page)
        time.sleep(1.0)
        status = json.loads(page.text_content("#bodypad-status"))  # refreshed 5 times a second
        drawn = page.evaluate("window.bodypad.lastDrawn")
        rules_text = page.text_content("#rules")
        calibration_text = page.text_content("#calibration")
        frames_before, t_before = status["frames_received"], time.monotonic()
        time.sleep(1.0)
        received = json.loads(page.text_content("#bodypad-status"))["frames_received"] - frames_before
        rate = received / (time.monotonic() - t_before)
    pose = truth.pose_at(drawn["t_s"])
    assert pose is not None, "the frame drawn is not one the pipeline produced"
    assert server.frame(drawn["id"])["t_s"] == drawn["t_s"]  # same frame id, same pipeline tick
    np.testing.assert_allclose(np.array(drawn["joints"], dtype=float), pose.joint_m, atol=6e-6)
    assert drawn["segments"][SEGMENT_INDEX[STALE]] == "stale" and drawn["segments"][SEGMENT_INDEX[ROM]] == "rom"
    assert drawn["rules"] == RULES
    assert drawn["sensors"][0]["name"] == "chest" and drawn["sensors"][0]["rate_hz"] > 100
    assert status["connected"] and status["session"] == server.session and 0 < status["last_drawn_id"] <= drawn["id"]
    assert "walk" in rules_text and "firing" in rules_text and "holds key:w" in rules_text
    assert "N-pose" in calibration_text and "stand still" in calibration_text
    assert rate >= 30, f"page received {rate:.1f} frames/s"


def test_screenshot_shows_the_skeleton_in_its_state_colours_and_the_view_orbits(live, tmp_path):
    from PIL import Image

    server, _, _ = live
    with browser_page() as page:
        page.goto(server.url)
        wait_drawn(page)
        time.sleep(0.5)
        path = tmp_path / "viewer.png"
        page.locator("#view").screenshot(path=str(path))
        home = page.evaluate("({...window.bodypad.camera})")
        page.mouse.move(300, 300)
        page.mouse.down()
        page.mouse.move(380, 260, steps=5)
        page.mouse.up()
        page.mouse.wheel(0, 400)
        moved = page.evaluate("({...window.bodypad.camera})")
        page.keyboard.press("r")
        reset = page.evaluate("({...window.bodypad.camera})")
    assert moved["yaw"] != home["yaw"] and moved["pitch"] != home["pitch"] and moved["dist"] > home["dist"]
    assert (reset["yaw"], reset["pitch"], reset["dist"]) == (home["yaw"], home["pitch"], home["dist"])
    pixels = np.asarray(Image.open(path).convert("RGB"), dtype=int)
    counts = {state: int((np.abs(pixels - rgb).max(axis=2) <= 24).sum()) for state, rgb in COLOURS.items()}
    # At the default view the body is ~1.75 m tall in a 700 px canvas: limbs are many pixels each.
    assert counts["ok"] > 2000, counts
    assert counts["stale"] > 100 and counts["rom"] > 100, counts
    background = (np.abs(pixels - (20, 23, 28)).max(axis=2) <= 6).mean()
    assert 0.3 < background < 0.99, background  # drawn on, not blank


def test_page_reconnects_by_itself_after_the_server_restarts(live):
    server, _, _ = live
    with browser_page() as page:
        page.goto(server.url)
        wait_drawn(page)
        first_session = server.session
        server.close()
        page.wait_for_function("window.bodypad.status.connected === false", timeout=10000)
        time.sleep(0.5)
        server.start()  # same port, a new session: frame ids start again from 1
        assert server.session != first_session
        page.wait_for_function(
            f"window.bodypad.status.connected && window.bodypad.status.session === '{server.session}' "
            "&& window.bodypad.lastDrawn && window.bodypad.lastDrawn.session === window.bodypad.status.session",
            timeout=15000)
        status = page.evaluate("window.bodypad.status")
    assert status["connects"] >= 2
