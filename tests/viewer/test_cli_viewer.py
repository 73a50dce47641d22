"""`bodypad run … --viewer` as a user starts it: the real CLI, the real pipeline, headless Chromium.

The run goes through fusion, the skeleton stage (calibrating from the scenario's calibration
routine), features and the FPS profile's rules; the page's record of the frame it drew is
compared with the frame the pipeline published under the same id (`/frame.json?id=N`).
"""

import json
import re
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest

from tests.support.viewer import COLOURS, browser_page, chromium_available

pytest.importorskip("playwright.sync_api", reason="pip install playwright (drives /usr/bin/chromium)")
pytestmark = pytest.mark.skipif(not chromium_available(), reason="apt-get install chromium")


def fetch_json(url):
    with urllib.request.urlopen(url, timeout=5) as response:
        return json.loads(response.read())


def test_run_with_viewer_serves_what_the_pipeline_computed(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "bodypad", "run", "sim://fps-demo", "--profile", "fps",
                             "--viewer", "--port", "0", "--duration", "40", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        url = None
        deadline = time.monotonic() + 30
        while url is None and time.monotonic() < deadline:
            match = re.search(r"viewer on (http://127\.0\.0\.1:\d+/)", proc.stderr.readline())
            url = match.group(1) if match else None
        assert url is not None, "bodypad run did not print the viewer URL"
        with browser_page() as page:
            page.goto(url)
            page.wait_for_function("window.bodypad && window.bodypad.lastDrawn", timeout=20_000)
            guidance = ""
            for _ in range(100):  # the run starts by calibrating: the page shows what to do
                guidance = page.text_content("#calibration") or ""
                if "N-pose" in guidance:
                    break
                time.sleep(0.1)
            time.sleep(1.0)
            drawn = page.evaluate("window.bodypad.lastDrawn")
            rules_text = page.text_content("#rules") or ""
            shot = tmp_path / "viewer.png"
            page.locator("#view").screenshot(path=str(shot))
        published = fetch_json(f"{url}frame.json?id={drawn['id']}")
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=20)
    assert "N-pose" in guidance
    assert published["id"] == drawn["id"] and published["t_s"] == drawn["t_s"]
    np.testing.assert_allclose(np.array(drawn["joints"]), np.array(published["joints"]), atol=1e-9)
    assert len(drawn["joints"]) == 15 and np.ptp(np.array(drawn["joints"])[:, 2]) > 1.0  # a standing body
    assert drawn["rules"] == published["rules"] and drawn["rules"]["rules"]  # the rule states of that frame
    assert published["sensors"][0]["name"] == "chest"
    # the canvas shows the skeleton: segment-green pixels (ok) on the dark background, not a blank canvas
    from PIL import Image

    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=int)
    # while it calibrates the body is drawn grey (not yet driven by calibrated sensors), then green
    drawn_px = sum(int((np.abs(pixels - rgb).max(axis=2) <= 24).sum()) for rgb in (COLOURS["ok"], COLOURS["stale"]))
    assert drawn_px > 2000, f"only {drawn_px} skeleton pixels in the screenshot"
    background = (np.abs(pixels - (20, 23, 28)).max(axis=2) <= 6).mean()
    assert 0.3 < background < 0.99, background  # drawn on, not blank
    assert "walk" in rules_text and "fire" in rules_text
    assert proc.returncode == 0, err
    assert "Traceback" not in err
