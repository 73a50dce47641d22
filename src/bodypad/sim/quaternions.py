"""Small batched quaternion helpers for the simulator (scalar-first ``(w, x, y, z)``, Hamilton product).

Plain numpy on arrays of shape (..., 4): the simulator composes thousands of rotations per block,
and elementwise numpy is several times faster here than building `scipy.spatial.transform.Rotation`
objects for every step. Tests check them against scipy.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core.skeleton import rotate

Array = NDArray[np.float64]

__all__ = ["axis_angle", "conjugate", "from_matrix", "from_rotvec", "multiply", "rotate", "to_rotvec"]


def multiply(a: Array, b: Array) -> Array:
    """``a ⊗ b`` (apply b first), broadcasting over leading axes."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def conjugate(q: Array) -> Array:
    """The inverse of a unit quaternion."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def axis_angle(axis: ArrayLike, angle_rad: ArrayLike) -> Array:
    """Rotations by `angle_rad` (N,) about unit `axis` ((3,) or (N, 3)): (N, 4)."""
    half = 0.5 * np.asarray(angle_rad, dtype=np.float64)
    axis = np.asarray(axis, dtype=np.float64)
    return np.concatenate([np.cos(half)[..., None], np.sin(half)[..., None] * axis], axis=-1)


def from_rotvec(rotvec: Array) -> Array:
    """Rotation vectors (..., 3) (axis times angle, rad) to quaternions (..., 4)."""
    angle = np.linalg.norm(rotvec, axis=-1)
    half = 0.5 * angle
    # sin(half)/angle with its limit 1/2 at zero.
    scale = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0), 0.5 - angle ** 2 / 48.0)
    return np.concatenate([np.cos(half)[..., None], scale[..., None] * rotvec], axis=-1)


def to_rotvec(q: Array) -> Array:
    """Quaternions (..., 4) to rotation vectors (..., 3), angle in [0, pi]."""
    q = np.where(q[..., :1] < 0, -q, q)
    vec = q[..., 1:]
    s = np.linalg.norm(vec, axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 0])
    scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 2.0 / np.maximum(q[..., 0], 1e-12))
    return scale[..., None] * vec


def from_matrix(m: Array) -> Array:
    """Rotation matrices (..., 3, 3) to unit quaternions (..., 4) (Shepperd's method, w >= 0)."""
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    d21, d02, d10 = m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]
    s01, s02, s12 = m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1]
    trace = m00 + m11 + m22
    candidates = np.stack([
        np.stack([1 + trace, d21, d02, d10], -1),
        np.stack([d21, 1 + m00 - m11 - m22, s01, s02], -1),
        np.stack([d02, s01, 1 - m00 + m11 - m22, s12], -1),
        np.stack([d10, s02, s12, 1 - m00 - m11 + m22], -1),
    ], axis=-2)
    best = np.argmax(np.stack([trace, m00, m11, m22], axis=-1), axis=-1)
    q = np.take_along_axis(candidates, best[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)
