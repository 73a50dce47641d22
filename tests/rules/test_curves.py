"""Analog response curves (bodypad.core.curves): values at known points, monotonicity, continuity."""

import math

import numpy as np
import pytest

from bodypad.core.curves import AnalogCurve, RateLimiter, clamp, deadzone, expo, gain, invert


def test_deadzone_is_zero_inside_and_continuous_outside():
    assert deadzone(0.5, 1.0) == 0.0
    assert deadzone(1.0, 1.0) == 0.0
    assert deadzone(-1.0, 1.0) == 0.0
    assert deadzone(3.0, 1.0) == 2.0
    assert deadzone(-3.0, 1.0) == -2.0
    assert deadzone(1.0 + 1e-12, 1.0) == pytest.approx(0.0, abs=1e-11)
    assert deadzone(7.0, 0.0) == 7.0
    with pytest.raises(ValueError):
        deadzone(1.0, -0.1)


def test_gain_invert_clamp():
    assert gain(2.5, 4.0) == 10.0
    assert invert(3.0) == -3.0
    assert clamp(5.0, -1.0, 1.0) == 1.0
    assert clamp(-5.0, -1.0, 1.0) == -1.0
    assert clamp(0.25, -1.0, 1.0) == 0.25
    assert clamp(float("nan"), -1.0, 1.0) == 0.0
    assert clamp(float("nan"), 0.2, 1.0) == 0.2
    with pytest.raises(ValueError):
        clamp(0.0, 1.0, -1.0)


def test_expo_known_points():
    assert expo(0.0, 0.5) == 0.0
    assert expo(1.0, 0.5) == 1.0
    assert expo(-1.0, 0.5) == -1.0
    assert expo(0.5, 0.0) == 0.5
    assert expo(0.5, 0.5) == pytest.approx(0.5 * 0.5 + 0.5 * 0.125)
    assert expo(0.5, 1.0) == pytest.approx(0.125)
    # normalised to the clamp limit: 450 of 900 is u = 0.5
    assert expo(450.0, 0.3, -900.0, 900.0) == pytest.approx(900 * (0.7 * 0.5 + 0.3 * 0.125))
    # asymmetric limits: each side its own
    assert expo(-0.25, 1.0, -0.5, 2.0) == pytest.approx(-0.5 * 0.125)
    # beyond the limit: along the end tangent, slope 1 + 2e
    assert expo(1.5, 0.5) == pytest.approx(1.0 + 2.0 * 0.5)
    # no finite limit on that side: unchanged
    assert expo(3.0, 0.5, -1.0, math.inf) == 3.0
    with pytest.raises(ValueError):
        expo(0.1, 1.5)


@pytest.mark.parametrize("e", [0.0, 0.2, 0.5, 0.9, 1.0])
def test_expo_is_monotonic_and_continuous(e):
    xs = np.linspace(-2.0, 2.0, 4001)
    ys = np.array([expo(x, e) for x in xs])
    assert np.all(np.diff(ys) >= 0)
    assert np.max(np.abs(np.diff(ys))) < 0.01  # no jumps, also not at |u| = 1
    if e < 1.0:
        assert np.all(np.diff(ys) > 0)
    # odd symmetry with symmetric limits
    np.testing.assert_allclose(ys, -ys[::-1], atol=1e-12)


def test_analog_curve_composes_in_the_documented_order():
    turn = AnalogCurve(gain=60.0, deadzone=5.0, expo=0.3, lo=-900.0, hi=900.0)
    assert turn(0.0) == 0.0
    assert turn(5.0) == 0.0
    assert turn(-4.9) == 0.0
    assert turn(20.0) == pytest.approx(900.0)
    assert turn(-20.0) == pytest.approx(-900.0)
    assert turn(45.0) == 900.0
    assert turn(12.5) == pytest.approx(900 * (0.7 * 0.5 + 0.3 * 0.125))
    assert turn(float("nan")) == 0.0
    assert turn.full_scale_input() == (20.0, 20.0)
    lean = np.linspace(-40, 40, 8001)
    out = np.array([turn(v) for v in lean])
    assert np.all(np.diff(out) >= 0)
    throttle = AnalogCurve(gain=1 / 0.7, center=-0.45, lo=0.0, hi=1.0)
    assert throttle(-0.58) == 0.0
    assert throttle(-0.45) == 0.0
    assert throttle(-0.1) == pytest.approx(0.5)
    assert throttle(0.25) == pytest.approx(1.0)
    assert throttle(0.6) == 1.0
    rudder = AnalogCurve(gain=0.1, deadzone=2.0, invert=True, lo=-1.0, hi=1.0)
    assert rudder(7.0) == pytest.approx(-0.5)
    assert rudder(-7.0) == pytest.approx(0.5)
    assert AnalogCurve(gain=0.0).full_scale_input() == (math.inf, math.inf)


def test_rate_limiter_steps_by_rate_times_dt():
    limiter = RateLimiter(2.0)
    assert limiter(5.0, 0.1) == 5.0  # first value passes
    assert limiter(0.0, 0.1) == pytest.approx(4.8)
    assert limiter(0.0, 0.5) == pytest.approx(3.8)
    assert limiter(3.9, 0.5) == 3.9  # within reach
    assert limiter(10.0, -1.0) == 3.9  # negative dt: no step
    limiter.reset(0.0)
    assert limiter(1.0, 0.25) == pytest.approx(0.5)
    limiter.reset()
    assert limiter(-7.0, 0.01) == -7.0
    with pytest.raises(ValueError):
        RateLimiter(0.0)

