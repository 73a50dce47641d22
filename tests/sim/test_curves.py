"""Smooth curves: the quintic Hermite meets its knots with the given derivatives; the step integral."""

import numpy as np
import pytest

from bodypad.sim.curves import bump, quintic_hermite, smootherstep, smootherstep_integral


def test_quintic_hermite_hits_values_and_derivatives():
    knots, values, d1, d2 = [0.0, 0.4, 1.0], [1.0, -2.0, 3.0], [0.5, 4.0, -1.0], [2.0, -10.0, 0.0]
    h = 1e-6
    assert quintic_hermite(np.array(knots), knots, values, d1, d2).tolist() == pytest.approx(values)
    for t, v1, v2 in [(0.4, 4.0, -10.0), (0.0 + 2 * h, 0.5, 2.0), (1.0 - 2 * h, -1.0, 0.0)]:
        y = quintic_hermite(np.array([t - h, t, t + h]), knots, values, d1, d2)
        assert (y[2] - y[0]) / (2 * h) == pytest.approx(v1, abs=1e-2)
        assert (y[2] - 2 * y[1] + y[0]) / h**2 == pytest.approx(v2, abs=0.05)


def test_smootherstep_and_its_integral():
    x = np.linspace(-0.5, 1.5, 2001)
    s = smootherstep(x)
    assert s[0] == 0 and s[-1] == 1 and np.all(np.diff(s) >= 0)
    numeric = np.concatenate([[0], np.cumsum((s[1:] + s[:-1]) / 2 * np.diff(x))])
    np.testing.assert_allclose(smootherstep_integral(x), numeric, atol=1e-6)
    assert bump(np.array([0.0, 0.5, 1.0, 2.0])).tolist() == [0.0, 1.0, 0.0, 0.0]
