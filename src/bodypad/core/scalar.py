"""Per-tick geometry on plain floats: one quaternion or 3-vector per call (`angular_velocities`: the
segments of one tick).

Quaternions are 4-sequences ``(w, x, y, z)``, scalar first, Hamilton product (``a ⊗ b`` applies ``b``
first); a segment-to-world ``q`` maps a vector as ``v_w = q ⊗ (0, v) ⊗ q*`` (`rotate`). Vectors are
3-sequences; lists, tuples and 1-D arrays all work, results are tuples of floats. Angles in rad.

For one quaternion at a time, arithmetic on Python floats is several times faster than a numpy call
with its fixed overhead (14 segments a tick: 3-4× faster than 14-row arrays). The batch twins, on arrays
``(..., 4)`` and ``(..., 3)``, are `bodypad.core.quat` (and `bodypad.core.calibration.heading_rad`,
`yaw_quat`); a kernel that does its twin's IEEE operations in the same order says so, so that the
two give equal results bit for bit. ``tests/core/test_scalar.py`` checks each kernel against its twin
and against scipy's `Rotation`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence
    from typing import TypeAlias

    import numpy as np

    #: A quaternion (4) or a 3-vector: a list, a tuple or a 1-D array of floats.
    Floats: TypeAlias = Sequence[float] | np.ndarray

__all__ = [
    "mul", "conj_mul", "mul_conj", "rotate", "to_matrix", "yaw_quat", "heading_rad", "angle_rad",
    "rotvec", "angular_velocities", "add", "sub", "dot", "norm", "clamp_unit", "vector_angle_rad",
]

Quat = tuple[float, float, float, float]
Vec3 = tuple[float, float, float]


# --------------------------------------------------------------------------------------- quaternions
def mul(a: Floats, b: Floats) -> Quat:
    """Hamilton product ``a ⊗ b``: `bodypad.core.quat.multiply`, operation for operation."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def conj_mul(a: Floats, b: Floats) -> Quat:
    """``a* ⊗ b`` (`b` seen from `a`), with the conjugate's signs folded into `mul`'s terms: the same
    results as ``mul(conjugate(a), b)`` and `bodypad.core.quat.multiply` of `conjugate`."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 + x1 * x2 + y1 * y2 + z1 * z2, w1 * x2 - x1 * w2 - y1 * z2 + z1 * y2,
            w1 * y2 + x1 * z2 - y1 * w2 - z1 * x2, w1 * z2 - x1 * y2 + y1 * x2 - z1 * w2)


def mul_conj(a: Floats, b: Floats) -> Quat:
    """``a ⊗ b*`` (the rotation from `b` to `a`), with the conjugate's signs folded into `mul`'s terms:
    the same results as `bodypad.core.quat.multiply` of ``a`` and ``conjugate(b)``."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 + x1 * x2 + y1 * y2 + z1 * z2, x1 * w2 - w1 * x2 - y1 * z2 + z1 * y2,
            x1 * z2 - w1 * y2 + y1 * w2 - z1 * x2, -w1 * z2 - x1 * y2 + y1 * x2 + z1 * w2)


def rotate(q: Floats, v: Floats) -> Vec3:
    """``q ⊗ (0, v) ⊗ q*`` for a unit `q`: ``v + w·t + u × t`` with ``t = 2 u × v``, ``u = (x, y, z)``;
    `bodypad.core.quat.rotate`, operation for operation."""
    w, x, y, z = q
    vx, vy, vz = v
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx))


def to_matrix(q: Floats) -> tuple[Vec3, Vec3, Vec3]:
    """Rows of the rotation matrix ``R`` with ``R·v = rotate(q, v)``; `q` need not be unit (``s = 2/|q|²``;
    NaN for a zero `q`). The batch `bodypad.core.quat.to_matrix` normalises first: equal to rounding."""
    w, x, y, z = q
    n2 = w * w + x * x + y * y + z * z
    s = 2.0 / n2 if n2 > 0.0 else float("nan")
    return ((1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)),
            (s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x)),
            (s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y)))


def yaw_quat(yaw_rad: float) -> Quat:
    """Rotation by `yaw_rad` about world z: `bodypad.core.calibration.yaw_quat` of one angle."""
    return (math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2))


def heading_rad(q: Floats) -> float:
    """Heading (rad, about world z, from +x towards +y) of the body x axis of a unit `q`: the first
    column of its matrix; when that axis points (nearly) up or down (``|x_z| > 0.9``) the −z/+z axis
    says where the segment faces. `bodypad.core.calibration.heading_rad` of one quaternion."""
    w, x, y, z = q
    fx, fy, fz = 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y)
    if abs(fz) > 0.9:
        s = -1.0 if fz > 0 else 1.0
        fx, fy = s * 2.0 * (x * z + w * y), s * 2.0 * (y * z - w * x)
    return math.atan2(fy, fx)


def angle_rad(q: Floats) -> float:
    """Rotation angle of a unit `q`, rad in [0, π]: ``2·atan2(|v|, |w|)`` (`bodypad.core.quat.angle`)."""
    w, x, y, z = q
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


def rotvec(q: Floats) -> Vec3:
    """Rotation vector (axis × angle, rad, angle in [0, π]) of a unit `q` (`bodypad.core.quat.to_rotvec`):
    with ``w >= 0`` and `w` clipped to [-1, 1], ``θ = 2·atan2(|v|, w)`` along `v`; ``(2 / w)·v`` when
    ``|v| < 1e-8``. ``|v|²`` is summed x, y, z."""
    w, x, y, z = q
    if w < 0.0:  # canonical: w >= 0
        w, x, y, z = -w, -x, -y, -z
    w = -1.0 if w < -1.0 else 1.0 if w > 1.0 else w
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-8:
        k = 2.0 / w if w != 0.0 else math.copysign(math.inf, w)
    else:
        k = 2.0 * math.atan2(s, w) / s
    return k * x, k * y, k * z


def angular_velocities(quats: Sequence[Floats], quats_prev: Sequence[Floats], dt_s: float,
                       order: Iterable[tuple[int, int]] | None = None) -> list[Vec3]:
    """Angular velocity of each row (rad/s; world frame for segment-to-world quaternions) turning
    ``quats_prev[i]`` into ``quats[i]`` over `dt_s`: the rotation vector of ``q ⊗ q_prev*`` divided by
    `dt_s`, for all the segments of a tick in one call.

    `order` (row, earlier row or -1), every row once: a row whose quaternions, now and before, are the
    same objects as the earlier row's (an unsensed segment following another) takes its result; None
    computes every row in turn.

    The product is `mul_conj`'s, written out in the loop; the rotation vector has its own operation
    order, not `rotvec`'s, which it matches to rounding: ``|v|²`` summed x, z, y; `w` not clipped;
    ``k = 2·atan2(|v|, |w|) / |v|``, or exactly 2 when ``|v| <= 1e-8``, negated for ``w < 0``; each
    component ``(k·v) / dt_s``. ``tests/core/test_scalar.py`` pins both, bit for bit."""
    sqrt, atan2 = math.sqrt, math.atan2
    out: list[Any] = [None] * len(quats)
    if order is None:
        order = [(i, -1) for i in range(len(quats))]
    for i, j in order:
        a = quats[i]
        b = quats_prev[i]
        if j >= 0 and a is quats[j] and b is quats_prev[j]:
            out[i] = out[j]
            continue
        w1, x1, y1, z1 = a
        w2, x2, y2, z2 = b
        w = w1 * w2 + x1 * x2 + y1 * y2 + z1 * z2
        x = x1 * w2 - w1 * x2 - y1 * z2 + z1 * y2
        y = x1 * z2 - w1 * y2 + y1 * w2 - z1 * x2
        z = -w1 * z2 - x1 * y2 + y1 * x2 + z1 * w2
        s = sqrt(x * x + z * z + y * y)
        k = 2.0 * atan2(s, abs(w)) / s if s > 1e-8 else 2.0
        if w < 0.0:
            k = -k
        out[i] = ((k * x) / dt_s, (k * y) / dt_s, (k * z) / dt_s)
    return out


# --------------------------------------------------------------------------------------- 3-vectors
def add(a: Floats, b: Floats) -> Vec3:
    """``a + b``."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Floats, b: Floats) -> Vec3:
    """``a - b``."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot(a: Floats, b: Floats) -> float:
    """``a · b``, summed x, y, z."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a: Floats) -> float:
    """Euclidean length ``|a|``, squares summed x, y, z."""
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def clamp_unit(c: float) -> float:
    """`c` limited to [-1, 1] (for `math.acos`, `math.asin`): ``max(-1.0, min(1.0, c))`` without the
    builtins' call overhead (NaN gives 1.0, as there)."""
    c = c if c < 1.0 else 1.0
    return c if c > -1.0 else -1.0


def vector_angle_rad(a: Floats, b: Floats) -> float:
    """Angle between two 3-vectors, rad in [0, π]: ``acos(a·b / (|a| |b|))`` with `norm` and `dot` written
    out; 0 when either is shorter than 1e-9."""
    ax, ay, az = a
    bx, by, bz = b
    na = math.sqrt(ax * ax + ay * ay + az * az)
    nb = math.sqrt(bx * bx + by * by + bz * bz)
    if na < 1e-9 or nb < 1e-9:
        return 0.0
    return math.acos(clamp_unit((ax * bx + ay * by + az * bz) / (na * nb)))
