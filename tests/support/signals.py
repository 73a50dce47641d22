"""Synthetic IMU signals: a known orientation track with the gravity and field a sensor on it reads, and a motion."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from bodypad.core import quat as Q
from bodypad.core.frames import STANDARD_GRAVITY_M_S2 as G0

#: Default sample rate of the tracks, Hz.
RATE = 200.0
#: a magnetic field pointing north with 60° dip, µT (world ENU: north is +y)
MAG_WORLD_UT = np.array([0.0, 25.0 * math.cos(math.radians(60)), -25.0 * math.sin(math.radians(60))])


def synth(
    omega,
    seconds: float,
    q0=(1.0, 0.0, 0.0, 0.0),
    rate: float = RATE,
    gyr_noise: float = 0.0,
    acc_noise: float = 0.0,
    bias=(0.0, 0.0, 0.0),
    seed: int = 0,
):
    """Track with body rate ``omega(t) -> (3,)`` rad/s. Returns t (N,), acc, gyr, mag (N, 3), truth (N, 4)."""
    n = int(round(seconds * rate))
    t = np.arange(n) / rate
    w = np.array([omega(tk) for tk in t], dtype=float).reshape(n, 3)
    r = Rotation.from_quat(Q.to_scipy(np.asarray(q0, dtype=float)))
    steps = Rotation.from_rotvec(w / rate)
    mats = np.empty((n, 3, 3))
    for k in range(n):
        if k:
            r = r * steps[k]  # body-frame increment: q_k = q_{k-1} ⊗ exp(ω_k T)
        mats[k] = r.as_matrix()
    truth = Q.from_matrix(mats)
    acc = np.einsum("nji,j->ni", mats, np.array([0.0, 0.0, G0]))  # Rᵀ·(0, 0, g)
    mag = np.einsum("nji,j->ni", mats, MAG_WORLD_UT)
    rng = np.random.default_rng(seed)
    gyr = w + np.asarray(bias) + rng.normal(0.0, gyr_noise, w.shape) if gyr_noise else w + np.asarray(bias)
    if acc_noise:
        acc = acc + rng.normal(0.0, acc_noise, acc.shape)
    return t, acc, gyr, mag, truth


def wobble(t):
    """A smooth 3-axis motion, peak rates about 1 rad/s."""
    return np.array([0.8 * math.sin(1.3 * t), 0.6 * math.sin(0.7 * t + 1.0), 1.0 * math.cos(0.9 * t)])
