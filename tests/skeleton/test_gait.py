"""Gait detector (paper Algorithm 3): steps, support leg, walking stops within one step."""

import numpy as np

from bodypad.core.gait import GaitDetector


def march(detector, t0, t1, step_s=0.55, lift_m=0.12, rate_hz=100):
    """Alternate legs: each lifts its ankle for 60 % of a step; returns (t, state) per tick."""
    out = []
    for t in np.arange(t0, t1, 1 / rate_hz):
        k = int((t - t0) // step_s)
        frac = ((t - t0) % step_s) / step_s
        side = "left" if k % 2 == 0 else "right"
        lift = lift_m * np.sin(np.pi * frac / 0.6) if frac < 0.6 else 0.0
        z = {"left": -0.85, "right": -0.85}
        z[side] += lift
        out.append((t, detector.update(float(t), z)))
    return out


def test_steps_support_and_cadence():
    g = GaitDetector()
    states = march(g, 0.0, 5.5)
    strikes = [(t, s) for t, st in states for s in ("left", "right") for _ in getattr(st, s).heel_strikes_s]
    assert len(strikes) >= 8
    assert [s for _, s in strikes[:4]] == ["left", "right", "left", "right"]
    assert np.allclose(np.diff([t for t, _ in strikes]), 0.55, atol=0.02)
    last = states[-1][1]
    assert last.walking and abs(last.cadence_steps_min - 60 / 0.55) < 3
    # while a leg swings, the other one supports the body
    for _, st in states:
        if st.left.phase == "swing":
            assert st.support == "right"
        if st.right.phase == "swing":
            assert st.support == "left"


def test_walking_stops_within_one_step():
    g = GaitDetector()
    march(g, 0.0, 4.4)
    last_strike = g.last_strike_s
    stopped_at = None
    for t in np.arange(4.4, 6.0, 0.01):
        if not g.update(float(t), {"left": -0.85, "right": -0.85}).walking:
            stopped_at = t
            break
    assert stopped_at is not None and stopped_at - last_strike <= 0.55


def test_standing_and_weight_shift_are_not_walking():
    g = GaitDetector()
    for t in np.arange(0, 3, 0.01):
        st = g.update(float(t), {"left": -0.85, "right": -0.85 + 0.02 * np.sin(t)})
        assert not st.walking and st.left.phase == st.right.phase == "stance"
