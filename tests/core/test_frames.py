"""Mount strings and the world frame."""

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bodypad.core import quat as Q
from bodypad.core.frames import GRAVITY_WORLD_M_S2, IDENTITY_MOUNT, WORLD_UP, Mount, MountError, tilt_from_acc
from bodypad.errors import BodypadError


def all_remaps():
    for perm in itertools.permutations("XYZ"):
        for signs in itertools.product("+-", repeat=3):
            yield "".join(s + a for s, a in zip(signs, perm, strict=True))


def test_world_frame_is_z_up():
    assert WORLD_UP.tolist() == [0, 0, 1]
    assert GRAVITY_WORLD_M_S2[2] < 0


def test_identity_and_documented_example():
    m = Mount.parse("+X+Y+Z")
    assert m.is_identity and m == IDENTITY_MOUNT
    m = Mount.parse("+X-Z+Y")
    # mounted x = sensor +X, mounted y = sensor -Z, mounted z = sensor +Y
    np.testing.assert_array_equal(m.matrix, [[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    np.testing.assert_array_equal(m.apply([1.0, 2.0, 3.0]), [1.0, -3.0, 2.0])
    assert m.apply3(1.0, 2.0, 3.0) == (1.0, -3.0, 2.0)
    assert str(Mount.parse(" +x -z +y ")) == "+X-Z+Y"


def test_exactly_the_24_rotations_parse_and_the_24_mirrors_are_rejected():
    good, bad = [], []
    for text in all_remaps():
        try:
            good.append(Mount.parse(text))
        except MountError as exc:
            assert "mirror" in str(exc)
            bad.append(text)
    assert len(good) == 24 and len(bad) == 24
    for m in good:
        r = m.matrix
        np.testing.assert_allclose(r @ r.T, np.eye(3))
        assert np.linalg.det(r) == pytest.approx(1.0)
        v = np.random.default_rng(0).normal(size=(5, 3))
        np.testing.assert_allclose(m.apply(v), v @ r.T)
        np.testing.assert_allclose(Q.rotate(m.quat, v), m.apply(v), atol=1e-12)
        np.testing.assert_allclose(Rotation.from_quat(Q.to_scipy(m.quat)).as_matrix(), r, atol=1e-12)


@pytest.mark.parametrize("text", ["", "XYZ", "X+Y+Z", "+X+X+Z", "+X+Y", "+A+Y+Z", "+X+Y+Z+X", "++X+Y+Z",
                                  "+X,+Y,+Z", "+X+Y-Z"])
def test_malformed_or_mirrored_mounts_raise_a_clear_error(text):
    with pytest.raises(MountError) as info:
        Mount.parse(text)
    assert isinstance(info.value, BodypadError)
    assert "e.g." in str(info.value)  # restates the grammar


def test_non_string_mount():
    with pytest.raises(MountError):
        Mount.parse(123)  # type: ignore[arg-type]


def test_same_convention_as_imufusion_alignment():
    imufusion = pytest.importorskip("imufusion")
    v = np.array([0.1, -2.0, 3.5])
    for m in (Mount.parse(t) for t in all_remaps() if _is_rotation(t)):
        name = "ALIGNMENT_" + "".join(("P" if s > 0 else "N") + "XYZ"[a] for a, s in zip(m.axes, m.signs,
                                                                                       strict=True))
        np.testing.assert_allclose(imufusion.remap(v, getattr(imufusion, name)), m.apply(v), atol=1e-6)


def _is_rotation(text):
    try:
        Mount.parse(text)
        return True
    except MountError:
        return False


def test_tilt_from_acc_points_measured_up_to_world_up():
    rng = np.random.default_rng(3)
    acc = rng.normal(size=(20, 3)) * 5
    q = tilt_from_acc(acc)
    up = Q.rotate(q, acc / np.linalg.norm(acc, axis=1, keepdims=True))
    np.testing.assert_allclose(up, np.broadcast_to(WORLD_UP, up.shape), atol=1e-12)
    # zero heading: the rotation axis is horizontal
    np.testing.assert_allclose(q[:, 3], 0.0, atol=1e-12)
