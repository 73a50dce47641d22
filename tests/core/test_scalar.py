"""The per-tick float kernels (`bodypad.core.scalar`) and their numpy twins, each run through the same
properties: against scipy's `Rotation` (tolerances below), and against each other.

Every test runs once per implementation (`IMPLS`): "scalar" calls the float kernel once per row, "batch"
calls the array function on the whole (N, 4) batch (N >= 1, so never its one-quaternion fast path).
Kernels documented as doing their twin's operations in the same order must agree bit for bit.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from bodypad.core import calibration, features, scalar
from bodypad.core import quat as Q
from bodypad.core.kinematics import joints_from_offsets, relative_joints
from bodypad.core.skeleton import Skeleton, forward_kinematics

#: scipy agreement for products, rotations and matrices of unit quaternions (a few ulp of 1).
TOL = 1e-12
#: scalar against batch where the operations differ (norms summed in another order, numpy's own cos and atan2).
TWIN_TOL = 1e-14
#: angles from acos lose precision near 0 and pi (the slope is infinite there): about sqrt(eps).
ACOS_TOL = 1e-7


def _rows(kernel, *arrays):
    """Call a float kernel once per row of the (N, ...) arrays; stack the results."""
    return np.array([kernel(*row) for row in zip(*(np.asarray(a).tolist() for a in arrays), strict=True)])


class Scalar:
    """`bodypad.core.scalar`, one quaternion or vector per call (`angular_velocities`: the rows in one call)."""

    mul = staticmethod(lambda a, b: _rows(scalar.mul, a, b))
    conj_mul = staticmethod(lambda a, b: _rows(scalar.conj_mul, a, b))
    mul_conj = staticmethod(lambda a, b: _rows(scalar.mul_conj, a, b))
    rotate = staticmethod(lambda q, v: _rows(scalar.rotate, q, v))
    to_matrix = staticmethod(lambda q: _rows(scalar.to_matrix, q))
    angle = staticmethod(lambda q: _rows(scalar.angle_rad, q))
    rotvec = staticmethod(lambda q: _rows(scalar.rotvec, q))
    heading = staticmethod(lambda q: _rows(scalar.heading_rad, q))
    yaw_quat = staticmethod(lambda yaw: _rows(scalar.yaw_quat, yaw))
    angular_velocity = staticmethod(
        lambda q, prev, dt: np.array(scalar.angular_velocities(q.tolist(), prev.tolist(), dt)))
    joints = staticmethod(lambda offsets: _rows(relative_joints, offsets))


class Batch:
    """The numpy twins: `bodypad.core.quat`, `bodypad.core.calibration`, `bodypad.core.kinematics`."""

    mul = staticmethod(Q.multiply)
    conj_mul = staticmethod(lambda a, b: Q.multiply(Q.conjugate(a), b))
    mul_conj = staticmethod(lambda a, b: Q.multiply(a, Q.conjugate(b)))
    rotate = staticmethod(Q.rotate)
    to_matrix = staticmethod(Q.to_matrix)
    angle = staticmethod(Q.angle)
    rotvec = staticmethod(Q.to_rotvec)
    heading = staticmethod(calibration.heading_rad)
    yaw_quat = staticmethod(calibration.yaw_quat)
    angular_velocity = staticmethod(lambda q, prev, dt: Q.to_rotvec(Q.multiply(q, Q.conjugate(prev))) / dt)
    joints = staticmethod(joints_from_offsets)


SKELETON = Skeleton.from_height(1.75)
IMPLS = pytest.mark.parametrize("impl", [Scalar, Batch], ids=["scalar", "batch"])

_unit = st.floats(-1.0, 1.0, allow_nan=False)


def quats_n(n):
    """(n, 4) unit quaternions (w, x, y, z)."""
    q = st.tuples(_unit, _unit, _unit, _unit).filter(lambda q: math.fsum(c * c for c in q) > 0.01)
    return st.lists(q, min_size=n, max_size=n).map(lambda rows: Q.normalize(np.array(rows)))


#: 1 to 8 unit quaternions, (N, 4).
quats = st.integers(1, 8).flatmap(quats_n)


def vectors(n, scale=10.0):
    """(n, 3) vectors with components in [-scale, scale]."""
    c = st.floats(-scale, scale, allow_nan=False)
    return st.lists(st.tuples(c, c, c), min_size=n, max_size=n).map(np.array)


def pairs(strategy_of_n):
    """A batch of quaternions and a second thing of the same length."""
    return quats.flatmap(lambda q: st.tuples(st.just(q), strategy_of_n(len(q))))


def rot(q):
    return Rotation.from_quat(Q.to_scipy(q))


def same_rotation(a, b, tol=TOL):
    """Row by row, `a` is `b` or `-b` (q and -q are one rotation; at a half turn ``w`` is about 0 and
    rounding picks the sign)."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    apart = np.minimum(np.abs(a - b).max(axis=-1), np.abs(a + b).max(axis=-1))
    np.testing.assert_array_less(apart, tol)


# --------------------------------------------------------------------------------------- against scipy
@IMPLS
@given(pairs(quats_n))
def test_products_compose_as_scipy_does(impl, ab):
    a, b = ab
    ra, rb = rot(a), rot(b)
    same_rotation(impl.mul(a, b), Q.from_scipy((ra * rb).as_quat()))
    same_rotation(impl.conj_mul(a, b), Q.from_scipy((ra.inv() * rb).as_quat()))
    same_rotation(impl.mul_conj(a, b), Q.from_scipy((ra * rb.inv()).as_quat()))


@IMPLS
@given(pairs(vectors))
def test_rotate_applies_the_rotation_as_scipy_does(impl, qv):
    q, v = qv
    np.testing.assert_allclose(impl.rotate(q, v), rot(q).apply(v), rtol=0, atol=10 * TOL)


@IMPLS
@given(quats, st.floats(0.1, 10.0))
def test_matrix_is_scipys_even_for_a_scaled_quaternion(impl, q, scale):
    np.testing.assert_allclose(impl.to_matrix(q * scale), rot(q).as_matrix(), rtol=0, atol=TOL)


@IMPLS
@given(quats)
def test_angle_and_rotation_vector_are_scipys(impl, q):
    angle = impl.angle(q)
    r = rot(q)
    np.testing.assert_allclose(angle, r.magnitude(), rtol=0, atol=TOL)
    rv = impl.rotvec(q)
    assert np.all(np.linalg.norm(rv, axis=-1) <= math.pi + TOL)
    same_rotation(Q.from_scipy(Rotation.from_rotvec(rv).as_quat()), q)  # at a half turn either sign is right
    away = np.abs(q[:, 0]) > 1e-6
    np.testing.assert_allclose(rv[away], r.as_rotvec()[away], rtol=0, atol=TOL)


@IMPLS
@given(pairs(quats_n), st.floats(1e-3, 0.1))
def test_angular_velocity_is_scipys_relative_rotation_over_the_step(impl, pair, dt_s):
    q, prev = pair
    rel = rot(q) * rot(prev).inv()
    assume(np.all(rel.magnitude() < math.pi - 1e-6))  # a half turn has two rotation vectors
    np.testing.assert_allclose(impl.angular_velocity(q, prev, dt_s), rel.as_rotvec() / dt_s,
                               rtol=0, atol=TOL / dt_s)


@IMPLS
@given(quats)
def test_heading_is_where_the_body_x_axis_points_or_else_its_z_axis(impl, q):
    m = rot(q).as_matrix()
    fwd, up = m[:, :, 0], m[:, :, 2]
    assume(np.all(np.abs(np.abs(fwd[:, 2]) - 0.9) > 1e-9))  # not on the switch between the two axes
    steep = np.abs(fwd[:, 2]) > 0.9
    faces = np.where(steep[:, None], -np.sign(fwd[:, 2])[:, None] * up, fwd)
    assume(np.all(np.hypot(faces[:, 0], faces[:, 1]) > 1e-6))  # a horizontal direction to speak of
    expected = np.arctan2(faces[:, 1], faces[:, 0])
    diff = (impl.heading(q) - expected + math.pi) % (2 * math.pi) - math.pi
    np.testing.assert_allclose(diff, 0.0, atol=1e-9)


@IMPLS
@given(st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=8).map(np.array))
def test_yaw_quat_turns_about_world_z(impl, yaw_rad):
    about_z = np.column_stack([np.zeros_like(yaw_rad), np.zeros_like(yaw_rad), yaw_rad])
    same_rotation(impl.yaw_quat(yaw_rad), Q.from_scipy(Rotation.from_rotvec(about_z).as_quat()))


@IMPLS
@given(quats_n(14))
def test_joints_from_offsets_are_the_forward_kinematics(impl, segment_quat):
    rest = SKELETON.rest_vectors_m
    pelvis_m = np.array([0.3, -0.2, 1.0])
    joints = impl.joints(Q.rotate(segment_quat, rest)[None])[0]
    np.testing.assert_allclose(pelvis_m + joints, forward_kinematics(pelvis_m, segment_quat, rest), rtol=0, atol=TOL)


# --------------------------------------------------------------------------------------- scalar against batch
@given(pairs(vectors), quats)
def test_the_kernels_that_follow_their_twins_operation_for_operation_agree_bit_for_bit(qv, b):
    q, v = qv
    a = q[: len(b)]
    b = b[: len(a)]
    for name in ("mul", "conj_mul", "mul_conj"):
        np.testing.assert_array_equal(getattr(Scalar, name)(a, b), getattr(Batch, name)(a, b), err_msg=name)
    np.testing.assert_array_equal(Scalar.rotate(q, v), Batch.rotate(q, v))


@given(pairs(quats_n), st.floats(1e-3, 0.1))
def test_angular_velocity_is_the_rotation_vector_of_mul_conj_bit_for_bit(pair, dt_s):
    quats, prev = (a.tolist() for a in pair)
    for q, p, rate in zip(quats, prev, scalar.angular_velocities(quats, prev, dt_s), strict=True):
        w, x, y, z = scalar.mul_conj(q, p)
        s = math.sqrt(x * x + z * z + y * y)  # the order of its docstring
        k = 2.0 * math.atan2(s, abs(w)) / s if s > 1e-8 else 2.0
        k = -k if w < 0.0 else k
        assert rate == ((k * x) / dt_s, (k * y) / dt_s, (k * z) / dt_s)


def test_angular_velocities_reuse_a_row_only_for_the_same_quaternion_objects():
    a, b = (0.9, 0.1, -0.3, 0.2), (0.8, 0.3, 0.1, -0.4)
    quats, prev = [a, a, (*a,)], [b, b, b]  # row 2 equals row 0 in value only
    order = ((0, -1), (1, 0), (2, 0))
    rates = scalar.angular_velocities(quats, prev, 0.01, order)
    assert rates[1] is rates[0] and rates[2] is not rates[0] and rates[2] == rates[0]


@settings(max_examples=50)
@given(quats, quats, st.floats(1e-3, 0.1))
def test_the_other_kernels_agree_with_their_twins_to_rounding(q, prev, dt_s):
    n = min(len(q), len(prev))
    q, prev = q[:n], prev[:n]
    for name in ("to_matrix", "angle", "rotvec", "heading"):
        np.testing.assert_allclose(getattr(Scalar, name)(q), getattr(Batch, name)(q), rtol=0, atol=TWIN_TOL,
                                   err_msg=name)
    np.testing.assert_allclose(Scalar.yaw_quat(q[:, 1] * 5), Batch.yaw_quat(q[:, 1] * 5), rtol=0, atol=TWIN_TOL)
    np.testing.assert_allclose(Scalar.angular_velocity(q, prev, dt_s), Batch.angular_velocity(q, prev, dt_s),
                               rtol=0, atol=TWIN_TOL / dt_s)


def test_the_one_quaternion_fast_paths_of_the_batch_functions_are_the_kernels():
    a, b = Q.normalize(np.array([0.3, -0.5, 0.2, 0.7])), Q.normalize(np.array([-0.1, 0.4, 0.9, -0.2]))
    assert Q.multiply(a, b).tolist() == list(scalar.mul(a.tolist(), b.tolist()))
    assert Q.to_matrix(a).tolist() == [list(r) for r in scalar.to_matrix(a.tolist())]
    assert calibration.heading_rad(a) == scalar.heading_rad(a.tolist())
    assert calibration.yaw_quat(0.7).tolist() == list(scalar.yaw_quat(0.7))


@given(quats, st.floats(0.5, 2.0))
def test_the_features_read_the_entries_of_to_matrix_bit_for_bit(q, scale):
    for row in (q * scale).tolist():
        (m00, _, m02), (m10, _, m12), (m20, m21, m22) = scalar.to_matrix(row)
        assert features.zyx_deg(row) == (math.degrees(math.atan2(m10, m00)),
                                         math.degrees(math.asin(scalar.clamp_unit(-m20))),
                                         math.degrees(math.atan2(m21, m22)))
        roll, pitch, heading = features.lean_deg(row)
        h = math.radians(heading)
        cos_h, sin_h = math.cos(h), math.sin(h)
        assert (roll, pitch) == (math.degrees(math.atan2(-(m02 * -sin_h + m12 * cos_h), m22)),
                                 math.degrees(math.atan2(m02 * cos_h + m12 * sin_h, m22)))


# --------------------------------------------------------------------------------------- 3-vectors
@given(vectors(2))
def test_vector_helpers(ab):
    a, b = ab.tolist()
    np.testing.assert_array_equal(scalar.add(a, b), np.add(a, b))
    np.testing.assert_array_equal(scalar.sub(a, b), np.subtract(a, b))
    assert scalar.dot(a, b) == pytest.approx(np.dot(a, b), abs=1e-12)
    assert scalar.norm(a) == pytest.approx(np.linalg.norm(a), abs=1e-12)
    angle = scalar.vector_angle_rad(a, b)
    if min(np.linalg.norm(a), np.linalg.norm(b)) < 1e-9:
        assert angle == 0.0
    else:  # atan2 of the cross and dot products: accurate at 0 and pi too
        assert angle == pytest.approx(math.atan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b)), abs=ACOS_TOL)


def test_vector_angle_ends_and_clamp():
    assert scalar.vector_angle_rad((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)) == 0.0
    assert scalar.vector_angle_rad((2.0, 0.0, 0.0), (3.0, 0.0, 0.0)) == 0.0
    assert scalar.vector_angle_rad((1.0, 1.0, 0.0), (-2.0, -2.0, 0.0)) == pytest.approx(math.pi)
    assert scalar.vector_angle_rad((0.0, 0.0, -1.0), (1.0, 0.0, 0.0)) == pytest.approx(math.pi / 2)
    assert [scalar.clamp_unit(c) for c in (-3.0, -1.0, 0.25, 1.0, 7.0)] == [-1.0, -1.0, 0.25, 1.0, 1.0]
    assert scalar.clamp_unit(math.nan) == 1.0  # as max(-1.0, min(1.0, nan))
