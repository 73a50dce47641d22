"""Sensors that go silent: one stops and comes back, then all of them are lost for a second.

The simulator's ``dropout=ID:T0-T1`` makes a sensor send nothing (no samples, HELLO or STATUS) and
then resume; the stages are the ones `bodypad.stages.build_stages` makes for a profile, on the
simulator's ground-truth skeleton (features, the rule engine, the output stage with its stall
watchdog, on the record backend).
"""

from __future__ import annotations

from bodypad.cli.status_format import status_line
from bodypad.pipeline import Pipeline
from tests.support.faults import RIGHT_FOREARM, SENSORS, fault_run, write_files

RIGHT_HAND = {"right_hand.raised", "right_hand.height_above_head_m", "right_hand.elevation_deg"}
LEFT_HAND = {"left_hand.raised", "left_hand.height_above_head_m", "left_hand.elevation_deg"}


def test_a_sensor_that_stops_goes_stale_its_rules_release_and_resume_when_it_is_back(tmp_path):
    scenario, profile = write_files(tmp_path)
    # Both hands are up 0.5-4 s and from 5 s on; the right forearm is silent 1.5-2.5 s.
    source, stages, timeline = fault_run(f"sim://{scenario}?speed=max&duration_s=6&dropout={RIGHT_FOREARM}:1.5-2.5",
                                         profile)
    summary = Pipeline(source, stages).run()
    assert summary.reason == "end of stream"

    assert timeline.held_at(1.4) == {"mouse_left", "q"}
    # Silent: its features are stale, its rule let go, the other hand's rule still holds.
    stale = timeline.stale_at(2.2)
    assert RIGHT_HAND <= stale and not stale & LEFT_HAND
    assert timeline.held_at(2.2) == {"q"}
    released = [(t, e) for t, events, _, _ in timeline.rows for e in events if type(e).__name__ == "Neutral"]
    assert len(released) == 1
    t_release, neutral = released[0]
    assert neutral.targets == ("mouse_left",) and "stale right_hand.raised" in neutral.reason
    assert 1.5 < t_release <= 1.5 + 0.25 + 0.01  # the sensor table's staleness limit (0.25 s)
    # Back: fresh again; the rule fires again on the next raise (rules re-arm on seeing the hand down).
    assert not timeline.stale_at(3.0) & RIGHT_HAND
    assert timeline.held_at(4.8) == frozenset()
    assert timeline.held_at(5.9) == {"mouse_left", "q"}
    # Nothing is left held after the run: the device saw every press matched by a release. (A starved
    # machine may add stall-watchdog release/restore pairs: counts, not an exact sequence.)
    calls = stages[-2].backend.calls
    assert calls.count(("press", "mouse_left")) == calls.count(("release", "mouse_left")) >= 2
    assert calls.count(("press", "q")) == calls.count(("release", "q")) >= 2
    assert stages[-2].backend.held.targets() == frozenset()
    assert summary.status["sensors"][RIGHT_FOREARM]["device_dropped"] > 0  # its STATUS counted the silence


def test_all_sensors_lost_releases_everything_and_the_status_says_so(tmp_path):
    scenario, profile = write_files(tmp_path)
    everyone = ",".join(f"{sid}:1.5-2.5" for sid in range(SENSORS))
    source, stages, timeline = fault_run(f"sim://{scenario}?speed=1&dropout={everyone}", profile)
    output = stages[-2]
    seen = []

    def on_status(status):
        seen.append((status["t_s"], status, output.backend.held.targets()))

    summary = Pipeline(source, stages, status_interval_s=0.1, on_status=on_status).run(duration_s=3.3)
    assert summary.reason == "duration"

    before = [held for t, _, held in seen if 1.0 < t < 1.45]
    during = [(status, held) for t, status, held in seen if 1.9 < t < 2.45]
    after = [held for t, _, held in seen if t > 2.9]
    assert before and all(held == {"mouse_left", "q"} for held in before)
    assert during and all(held == frozenset() for _, held in during)  # no tick reaches the rules: the watchdog let go
    for status, _ in during:
        assert status["stale"] == list(range(SENSORS))
        assert all(s["stale"] for s in status["sensors"])
        assert status["stages"]["output"]["held"] == []
        assert "sensors 0/10 live, no data" in status_line(status)
    assert output.stalls >= 1
    assert after and all(held == {"mouse_left", "q"} for held in after)  # hands still up when they came back
    assert output.backend.held.targets() == frozenset()  # and released at the end
    calls = output.backend.calls
    assert calls.count(("press", "q")) == calls.count(("release", "q")) >= 2
