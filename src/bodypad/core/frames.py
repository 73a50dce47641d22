"""The one world frame, and sensor mounting alignments given as named axis remaps.

World frame: right-handed, z up (gravity is ``-z``); after calibration the user faces ``+x``; body
frames are x forward, y left, z up. An accelerometer at rest measures the specific force
``+g·z_world`` expressed in its own frame, so "up" in sensor coordinates is the normalised
accelerometer reading at rest.

Mounting. A sensor board may be strapped on rotated by a multiple of 90° about its axes. Its mount is
written as three signed axis names, one for each axis of the *mounted* frame in the order x, y, z:
``"+X-Z+Y"`` means mounted x = sensor +X, mounted y = sensor −Z, mounted z = sensor +Y. (This is the
same convention as the axis "alignment" of x-io's Fusion library, e.g. ``PXNZPY``.) The remap must be a
proper rotation; a reflection such as ``"+X+Y-Z"`` is rejected. `Mount.apply` is the one place where the
remap is applied: the per-sensor fusion front-end (`bodypad.core.fusion.sensor`) remaps every
accelerometer, gyroscope and magnetometer sample before the filter sees it, so the filter's output is
the orientation of the mounted frame.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bodypad.core import quat as Q
from bodypad.errors import BodypadError

#: Standard gravity, m/s² (3rd CGPM, 1901).
STANDARD_GRAVITY_M_S2 = 9.80665
#: World up (unit vector, z-up world).
WORLD_UP = np.array([0.0, 0.0, 1.0])
#: Gravitational acceleration in the world frame, m/s².
GRAVITY_WORLD_M_S2 = np.array([0.0, 0.0, -STANDARD_GRAVITY_M_S2])

MOUNT_GRAMMAR = (
    'a mount is three signed sensor axes for the mounted x, y and z, e.g. "+X+Y+Z" (no remap) or '
    '"+X-Z+Y"; each of X, Y, Z exactly once, each with a sign, and the result must be a rotation '
    "(right-handed)"
)

_TOKEN = re.compile(r"([+-])([XYZ])")


class MountError(BodypadError):
    """A mount string that is malformed or describes a reflection instead of a rotation."""


@dataclass(frozen=True)
class Mount:
    """A signed axis permutation from sensor axes to mounted axes.

    ``axes[i]`` is the sensor axis index (0, 1, 2) feeding mounted axis ``i`` and ``signs[i]`` its sign.
    Build one with `Mount.parse`; `matrix` is the rotation ``R`` with ``v_mounted = R @ v_sensor``.
    """

    axes: tuple[int, int, int]
    signs: tuple[float, float, float]
    text: str = field(default="+X+Y+Z", compare=False)

    @classmethod
    def parse(cls, text: str) -> Mount:
        """Parse ``"+X-Z+Y"`` style text (case-insensitive, spaces ignored); raise `MountError` if invalid."""
        if not isinstance(text, str):
            raise MountError(f"mount must be a string, got {type(text).__name__}; {MOUNT_GRAMMAR}")
        s = text.replace(" ", "").upper()
        tokens = _TOKEN.findall(s)
        if len(tokens) != 3 or "".join(a + b for a, b in tokens) != s:
            raise MountError(f"bad mount {text!r}: {MOUNT_GRAMMAR}")
        axes = tuple("XYZ".index(a) for _, a in tokens)
        if sorted(axes) != [0, 1, 2]:
            raise MountError(f"bad mount {text!r}: an axis is repeated; {MOUNT_GRAMMAR}")
        signs = tuple(1.0 if sg == "+" else -1.0 for sg, _ in tokens)
        m = cls(axes=axes, signs=signs, text=s)  # type: ignore[arg-type]
        det = float(np.linalg.det(m.matrix))
        if det < 0.0:
            raise MountError(
                f"bad mount {text!r}: it is a mirror image (left-handed), not a rotation; flip the sign "
                f"of one axis; {MOUNT_GRAMMAR}"
            )
        return m

    @property
    def is_identity(self) -> bool:
        return self.axes == (0, 1, 2) and self.signs == (1.0, 1.0, 1.0)

    @property
    def matrix(self) -> NDArray[np.float64]:
        """Rotation matrix (3, 3) with ``v_mounted = R @ v_sensor``."""
        r = np.zeros((3, 3))
        for i, (a, s) in enumerate(zip(self.axes, self.signs, strict=True)):
            r[i, a] = s
        return r

    @property
    def quat(self) -> NDArray[np.float64]:
        """The same rotation as a unit quaternion (4,), (w, x, y, z): ``v_mounted = rotate(quat, v_sensor)``."""
        return Q.from_matrix(self.matrix)

    def apply(self, v: ArrayLike) -> NDArray[np.float64]:
        """Remap sensor-frame vectors (..., 3) to the mounted frame (..., 3) (any unit)."""
        a = np.asarray(v, dtype=np.float64)
        if a.shape[-1:] != (3,):
            raise ValueError(f"vectors must have shape (..., 3), got {a.shape}")
        return a[..., list(self.axes)] * np.asarray(self.signs)

    def apply3(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """Remap one vector given as three floats (the cheap per-sample path of `apply`)."""
        v = (x, y, z)
        a0, a1, a2 = self.axes
        s0, s1, s2 = self.signs
        return s0 * v[a0], s1 * v[a1], s2 * v[a2]

    def __str__(self) -> str:
        return self.text


IDENTITY_MOUNT = Mount(axes=(0, 1, 2), signs=(1.0, 1.0, 1.0), text="+X+Y+Z")


def tilt_from_acc(acc_m_s2: ArrayLike) -> NDArray[np.float64]:
    """Sensor-to-world quaternions (..., 4) with zero heading whose up matches accelerometer readings (..., 3).

    The shortest rotation taking the measured up direction (sensor frame) onto world +z; heading is
    the one that keeps the rotation axis horizontal.
    """
    a = np.asarray(acc_m_s2, dtype=np.float64)
    return Q.from_two_vectors(a, np.broadcast_to(WORLD_UP, a.shape))
