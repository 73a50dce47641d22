"""Batched unit quaternions, scalar first: ``q = (w, x, y, z)``.

Every function takes arrays of shape ``(..., 4)`` (quaternions) or ``(..., 3)`` (vectors) and broadcasts
over the leading axes, so one quaternion, an ``(N, 4)`` track and an ``(N, M, 4)`` set all work. Products
follow the Hamilton convention, ``q1 ⊗ q2`` applies ``q2`` first; a sensor-to-world quaternion ``q``
maps a sensor-frame vector to the world frame as ``v_w = q ⊗ (0, v_s) ⊗ q*`` (`rotate`).

scipy's `Rotation` stores ``(x, y, z, w)``: convert only at the edge with `to_scipy` / `from_scipy`.
`bodypad.core.scalar` holds the same geometry on plain floats, one quaternion per call (the per-tick path).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core import scalar

Array = NDArray[np.float64]

__all__ = [
    "identity",
    "normalize",
    "conjugate",
    "multiply",
    "rotate",
    "from_rotvec",
    "to_rotvec",
    "from_axis_angle",
    "to_matrix",
    "from_matrix",
    "angle",
    "angle_between",
    "canonical",
    "from_scipy",
    "to_scipy",
    "heading_inclination",
    "from_two_vectors",
]


def _q(q: ArrayLike) -> Array:
    a = np.asarray(q, dtype=np.float64)
    if a.shape[-1:] != (4,):
        raise ValueError(f"quaternions must have shape (..., 4), got {a.shape}")
    return a


def _v(v: ArrayLike) -> Array:
    a = np.asarray(v, dtype=np.float64)
    if a.shape[-1:] != (3,):
        raise ValueError(f"vectors must have shape (..., 3), got {a.shape}")
    return a


def identity(n: int | None = None) -> Array:
    """The identity rotation ``(1, 0, 0, 0)``: shape (4,) when ``n`` is None, else (n, 4)."""
    if n is None:
        return np.array([1.0, 0.0, 0.0, 0.0])
    out = np.zeros((n, 4))
    out[:, 0] = 1.0
    return out


def normalize(q: ArrayLike) -> Array:
    """Scale quaternions to unit norm, shape (..., 4). A zero quaternion becomes NaN (no direction)."""
    a = _q(q)
    with np.errstate(invalid="ignore", divide="ignore"):
        return a / np.linalg.norm(a, axis=-1, keepdims=True)


def conjugate(q: ArrayLike) -> Array:
    """``q* = (w, -x, -y, -z)``; for unit quaternions this is the inverse rotation. Shape (..., 4)."""
    a = _q(q).copy()
    a[..., 1:] *= -1.0
    return a


def multiply(q1: ArrayLike, q2: ArrayLike) -> Array:
    """Hamilton product ``q1 ⊗ q2`` (apply ``q2``, then ``q1``), broadcast over leading axes."""
    a = _q(q1)
    b = _q(q2)
    if a.shape == b.shape == (4,):  # one product: plain floats are several times faster than array ops
        return np.array(scalar.mul(a.tolist(), b.tolist()))
    w1, x1, y1, z1 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    w2, x2, y2, z2 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    out[..., 1] = w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2
    out[..., 2] = w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2
    out[..., 3] = w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2
    return out


def rotate(q: ArrayLike, v: ArrayLike) -> Array:
    """Rotate vectors by unit quaternions: ``q ⊗ (0, v) ⊗ q*``; q (..., 4), v (..., 3) -> (..., 3).

    Uses ``v' = v + w·t + u × t`` with ``t = 2 u × v``, ``u = (x, y, z)``, exact for unit ``q``; written
    out per component (on a few rows, `np.cross` costs more than the arithmetic), the operations of
    `bodypad.core.scalar.rotate`.
    """
    a = _q(q)
    vec = _v(v)
    lead = a.shape[:-1] if a.shape[:-1] == vec.shape[:-1] else np.broadcast_shapes(a.shape[:-1], vec.shape[:-1])
    w, x, y, z = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    vx, vy, vz = vec[..., 0], vec[..., 1], vec[..., 2]
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    out = np.empty(lead + (3,))
    out[..., 0] = vx + w * tx + (y * tz - z * ty)
    out[..., 1] = vy + w * ty + (z * tx - x * tz)
    out[..., 2] = vz + w * tz + (x * ty - y * tx)
    return out


def from_rotvec(rotvec: ArrayLike) -> Array:
    """Quaternion from rotation vectors (axis × angle in rad), (..., 3) -> (..., 4); stable near zero."""
    r = _v(rotvec)
    theta = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * theta
    small = theta < 1e-8
    # sin(theta/2)/theta, with its Taylor series near zero
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(small, 0.5 - theta**2 / 48.0, np.sin(half) / np.where(small, 1.0, theta))
    return np.concatenate([np.cos(half), k * r], axis=-1)


def to_rotvec(q: ArrayLike) -> Array:
    """Rotation vectors (axis × angle in rad, angle in [0, pi]) from unit quaternions, (..., 4) -> (..., 3)."""
    a = canonical(_q(q))
    w = np.clip(a[..., :1], -1.0, 1.0)
    u = a[..., 1:]
    s = np.linalg.norm(u, axis=-1, keepdims=True)
    theta = 2.0 * np.arctan2(s, w)
    small = s < 1e-8
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(small, 2.0 / np.where(small, w, 1.0), theta / np.where(small, 1.0, s))
    return k * u


def from_axis_angle(axis: ArrayLike, angle_rad: ArrayLike) -> Array:
    """Quaternion rotating by ``angle_rad`` about ``axis`` (need not be unit): (..., 3), (...) -> (..., 4)."""
    ax = _v(axis)
    ax = ax / np.linalg.norm(ax, axis=-1, keepdims=True)
    ang = np.asarray(angle_rad, dtype=np.float64)[..., None]
    return np.concatenate([np.cos(0.5 * ang), np.sin(0.5 * ang) * ax], axis=-1)


def to_matrix(q: ArrayLike) -> Array:
    """Rotation matrices ``R`` with ``R @ v == rotate(q, v)``, (..., 4) -> (..., 3, 3)."""
    a = _q(q)
    if a.shape == (4,):  # one matrix: plain floats are several times faster than array ops
        return np.array(scalar.to_matrix(a.tolist()))
    w, x, y, z = np.moveaxis(normalize(a), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def from_matrix(m: ArrayLike) -> Array:
    """Unit quaternions (w >= 0) from proper rotation matrices, (..., 3, 3) -> (..., 4).

    Shepperd's method: pick the largest of the four squared components to divide by, so it stays
    accurate for any rotation (S. W. Shepperd, J. Guidance and Control 1(3), 1978, doi:10.2514/3.55767b).
    """
    r = np.asarray(m, dtype=np.float64)
    if r.shape[-2:] != (3, 3):
        raise ValueError(f"rotation matrices must have shape (..., 3, 3), got {r.shape}")
    r00, r11, r22 = r[..., 0, 0], r[..., 1, 1], r[..., 2, 2]
    tr = r00 + r11 + r22
    cand = np.stack([tr, r00, r11, r22], axis=-1)
    pick = np.argmax(cand, axis=-1)
    out = np.empty(r.shape[:-2] + (4,))
    # each branch computes all four components from the largest one
    sw = np.sqrt(np.maximum(1.0 + tr, 1e-300)) * 2.0
    sx = np.sqrt(np.maximum(1.0 + r00 - r11 - r22, 1e-300)) * 2.0
    sy = np.sqrt(np.maximum(1.0 - r00 + r11 - r22, 1e-300)) * 2.0
    sz = np.sqrt(np.maximum(1.0 - r00 - r11 + r22, 1e-300)) * 2.0
    branches = [
        np.stack([0.25 * sw, (r[..., 2, 1] - r[..., 1, 2]) / sw, (r[..., 0, 2] - r[..., 2, 0]) / sw,
                  (r[..., 1, 0] - r[..., 0, 1]) / sw], axis=-1),
        np.stack([(r[..., 2, 1] - r[..., 1, 2]) / sx, 0.25 * sx, (r[..., 0, 1] + r[..., 1, 0]) / sx,
                  (r[..., 0, 2] + r[..., 2, 0]) / sx], axis=-1),
        np.stack([(r[..., 0, 2] - r[..., 2, 0]) / sy, (r[..., 0, 1] + r[..., 1, 0]) / sy, 0.25 * sy,
                  (r[..., 1, 2] + r[..., 2, 1]) / sy], axis=-1),
        np.stack([(r[..., 1, 0] - r[..., 0, 1]) / sz, (r[..., 0, 2] + r[..., 2, 0]) / sz,
                  (r[..., 1, 2] + r[..., 2, 1]) / sz, 0.25 * sz], axis=-1),
    ]
    for i, b in enumerate(branches):
        sel = pick == i
        out[sel] = b[sel]
    return canonical(normalize(out))


def canonical(q: ArrayLike) -> Array:
    """The same rotations with ``w >= 0`` (q and -q are one rotation), shape (..., 4)."""
    a = _q(q)
    return np.where(a[..., :1] < 0.0, -a, a)


def angle(q: ArrayLike) -> Array:
    """Rotation angle in rad, in [0, pi], of unit quaternions (..., 4) -> (...)."""
    a = _q(q)
    return 2.0 * np.arctan2(np.linalg.norm(a[..., 1:], axis=-1), np.abs(a[..., 0]))


def angle_between(q1: ArrayLike, q2: ArrayLike) -> Array:
    """Angle in rad, in [0, pi], of the rotation taking ``q2`` to ``q1`` (``q1 ⊗ q2*``), shape (...)."""
    return angle(multiply(q1, conjugate(q2)))


def from_scipy(xyzw: ArrayLike) -> Array:
    """From scipy's scalar-last ``(x, y, z, w)`` (e.g. ``Rotation.as_quat()``) to ``(w, x, y, z)``."""
    a = _q(xyzw)
    return np.concatenate([a[..., 3:], a[..., :3]], axis=-1)


def to_scipy(q: ArrayLike) -> Array:
    """From ``(w, x, y, z)`` to scipy's scalar-last ``(x, y, z, w)`` (for ``Rotation.from_quat``)."""
    a = _q(q)
    return np.concatenate([a[..., 1:], a[..., :1]], axis=-1)


def heading_inclination(q: ArrayLike) -> tuple[Array, Array]:
    """Split rotations into a heading (about world z) and an inclination part; angles in rad, shape (...).

    For ``q = q_heading ⊗ q_incl`` with ``q_heading`` about z and ``q_incl`` about a horizontal axis:
    heading ``2·atan(|z / w|)`` and inclination ``2·acos(sqrt(w² + z²))``. Applied to an earth-frame
    error quaternion ``q_est ⊗ q_ref*`` these are the heading and inclination errors of BROAD
    (Laidig et al., Data 6(7), 2021, doi:10.3390/data6070072).
    """
    a = normalize(q)
    w = a[..., 0]
    z = a[..., 3]
    heading = 2.0 * np.arctan2(np.abs(z), np.abs(w))
    inclination = 2.0 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0.0, 1.0))
    return heading, inclination


def from_two_vectors(v_from: ArrayLike, v_to: ArrayLike) -> Array:
    """Shortest-arc rotation taking the direction of ``v_from`` onto ``v_to``, (..., 3) -> (..., 4).

    Opposite vectors give a half turn about an axis perpendicular to ``v_from``.
    """
    a = _v(v_from)
    b = _v(v_to)
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    w = 1.0 + np.sum(a * b, axis=-1, keepdims=True)
    xyz = np.cross(a, b)
    opposite = w[..., 0] < 1e-12
    if np.any(opposite):
        # any axis perpendicular to a: cross with the least aligned basis vector
        basis = np.eye(3)[np.argmin(np.abs(a), axis=-1)]
        perp = np.cross(a, basis)
        perp = perp / np.linalg.norm(perp, axis=-1, keepdims=True)
        xyz = np.where(opposite[..., None], perp, xyz)
        w = np.where(opposite[..., None], 0.0, w)
    return normalize(np.concatenate([w, xyz], axis=-1))
