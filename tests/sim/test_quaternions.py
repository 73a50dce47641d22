"""The simulator's small quaternion helpers agree with scipy."""

import numpy as np
from scipy.spatial.transform import Rotation

from bodypad.sim import quaternions as q


def wxyz(r: Rotation) -> np.ndarray:
    x = r.as_quat()
    return np.concatenate([x[..., 3:], x[..., :3]], axis=-1)


def same_rotation(a, b, atol=1e-12):
    dots = np.abs(np.sum(a * b, axis=-1))
    np.testing.assert_allclose(dots, 1.0, atol=atol)


def test_against_scipy():
    rng = np.random.default_rng(0)
    a, b = Rotation.random(200, random_state=rng), Rotation.random(200, random_state=rng)
    same_rotation(q.multiply(wxyz(a), wxyz(b)), wxyz(a * b))
    rv = a.as_rotvec()
    same_rotation(q.from_rotvec(rv), wxyz(a))
    np.testing.assert_allclose(q.to_rotvec(wxyz(a)), rv, atol=1e-10)
    same_rotation(q.from_matrix(a.as_matrix()), wxyz(a))
    v = rng.normal(size=(200, 3))
    np.testing.assert_allclose(q.rotate(wxyz(a), v), a.apply(v), atol=1e-12)
    same_rotation(q.axis_angle([0, 0, 1], np.full(3, 0.3)), wxyz(Rotation.from_rotvec([[0, 0, 0.3]] * 3)))
    np.testing.assert_allclose(q.to_rotvec(q.from_rotvec(np.array([[1e-14, 0, 0]]))), [[1e-14, 0, 0]], atol=1e-20)
