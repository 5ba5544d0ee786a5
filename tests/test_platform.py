"""Stewart platform geometry and kinematics (paper Section II, Table I)."""
import math

import numpy as np
import pytest

from hexmca.conventions import matrix_from_euler_zyx
from hexmca.platform import (
    AXES,
    ForwardKinematicsError,
    PlatformLimits,
    default_geometry,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    leg_speeds,
    reach_along,
    symmetric_hexapod,
)

GEOM = default_geometry()


def test_neutral_pose_is_mid_stroke_with_equal_legs():
    r = inverse_kinematics(GEOM, np.zeros(6))
    np.testing.assert_allclose(r.lengths[0], 0.95, atol=1e-12)  # (0.5 + 1.4) / 2, Table I
    np.testing.assert_allclose(r.upper_joint_angles, 0, atol=1e-12)
    np.testing.assert_allclose(r.lower_joint_angles, 0, atol=1e-12)
    assert r.displacement[0] == pytest.approx(0, abs=1e-12)


def test_rotation_matrix_matches_eq3():
    """Eq. (3) with phi = yaw (about z), theta = pitch, psi = roll."""
    roll, pitch, yaw = 0.1, -0.2, 0.3
    cphi, sphi = math.cos(yaw), math.sin(yaw)
    cth, sth = math.cos(pitch), math.sin(pitch)
    cps, sps = math.cos(roll), math.sin(roll)
    eq3 = np.array([
        [cphi * cth, cphi * sth * sps - sphi * cps, cphi * sth * cps + sphi * sps],
        [sphi * cth, sphi * sth * sps + cphi * cps, sphi * sth * cps - cphi * sps],
        [-sth, cth * sps, cth * cps]])
    np.testing.assert_allclose(matrix_from_euler_zyx(roll, pitch, yaw), eq3, atol=1e-15)


def test_120_degree_symmetry():
    """Yawing the platform by 120 deg maps leg i to leg i+2: the same lengths, permuted."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(-1, 1, 6) * [0.1, 0.1, 0.05, 0.05, 0.05, 0.05]
        rz = matrix_from_euler_zyx(0, 0, 2 * math.pi / 3)
        # rotate the whole motion about z: position and attitude conjugated by Rz
        r = matrix_from_euler_zyx(*q[3:])
        r2 = rz @ r @ rz.T
        pitch = -math.asin(r2[2, 0])
        roll = math.atan2(r2[2, 1], r2[2, 2])
        yaw = math.atan2(r2[1, 0], r2[0, 0])
        q2 = np.concatenate([rz @ q[:3], [roll, pitch, yaw]])
        l1 = inverse_kinematics(GEOM, q).lengths[0]
        l2 = inverse_kinematics(GEOM, q2).lengths[0]
        np.testing.assert_allclose(np.roll(l1, 2), l2, atol=1e-12)


def test_hand_computed_heave():
    """Pure heave dz: each leg is sqrt(horizontal^2 + (h + dz)^2)."""
    horiz = np.linalg.norm((GEOM.platform_joints - GEOM.base_joints)[:, :2], axis=1)
    dz = 0.1
    expected = np.sqrt(horiz**2 + (GEOM.neutral_height + dz) ** 2)
    got = inverse_kinematics(GEOM, [0, 0, dz, 0, 0, 0]).lengths[0]
    np.testing.assert_allclose(got, expected, atol=1e-14)


def test_hand_computed_surge_leg_one():
    """Surge dx moves leg 1's upper joint by dx along x: |L0 + dx e_x|."""
    l0 = GEOM.neutral_leg_vectors[0]
    dx = 0.2
    got = inverse_kinematics(GEOM, [dx, 0, 0, 0, 0, 0]).lengths[0, 0]
    assert got == pytest.approx(np.linalg.norm(l0 + [dx, 0, 0]), abs=1e-14)
    # and the passive joint angle is the angle between L0 and L0 + dx e_x
    ang = inverse_kinematics(GEOM, [dx, 0, 0, 0, 0, 0]).lower_joint_angles[0, 0]
    c = np.dot(l0, l0 + [dx, 0, 0]) / (np.linalg.norm(l0) * np.linalg.norm(l0 + [dx, 0, 0]))
    assert ang == pytest.approx(math.acos(c), abs=1e-12)


def test_fk_inverts_ik_on_random_poses():
    """FK(IK(q)) = q, tolerance 1e-9 (Newton stops at 1e-12 m leg residual; the
    Jacobian's condition number near neutral is ~3, so pose error ~1e-11)."""
    rng = np.random.default_rng(42)
    count = 0
    while count < 50:
        q = rng.uniform(-1, 1, 6) * [0.2, 0.2, 0.15, 0.15, 0.15, 0.2]
        ik = inverse_kinematics(GEOM, q)
        if not ik.within_limits[0]:
            continue
        np.testing.assert_allclose(forward_kinematics(GEOM, ik.lengths[0]), q, atol=1e-9)
        count += 1


def test_fk_fails_clearly():
    # reachable lengths, but too few iterations
    with pytest.raises(ForwardKinematicsError, match="did not converge"):
        forward_kinematics(GEOM, np.full(6, 1.2), max_iter=2)
    # lengths no pose can have: legs 1 and 2 share a base pair 0.31 m apart
    # and end on platform joints 0.9 m apart, so 0.1 m and 0.1 m cannot close
    with pytest.raises(ForwardKinematicsError):
        forward_kinematics(GEOM, [0.1, 0.1, 0.95, 0.95, 0.95, 0.95], max_iter=30)
    with pytest.raises(ValueError, match="finite"):
        forward_kinematics(GEOM, [0.95] * 5 + [float("nan")])
    with pytest.raises(ValueError, match="shape"):
        forward_kinematics(GEOM, [0.95] * 5)


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.1, 0.1, 6)
    j = jacobian(GEOM, q)[0]
    h = 1e-6
    fd = np.empty((6, 6))
    for k in range(6):
        e = np.zeros(6)
        e[k] = h
        fd[:, k] = (inverse_kinematics(GEOM, q + e).lengths[0]
                    - inverse_kinematics(GEOM, q - e).lengths[0]) / (2 * h)
    np.testing.assert_allclose(j, fd, atol=1e-8)
    qd = rng.normal(size=6)
    np.testing.assert_allclose(leg_speeds(GEOM, q, qd)[0], fd @ qd, atol=1e-7)


def test_displacement_is_one_at_a_limit():
    x = reach_along(GEOM, 0)
    assert inverse_kinematics(GEOM, [x, 0, 0, 0, 0, 0]).displacement[0] == pytest.approx(1, abs=1e-4)
    assert inverse_kinematics(GEOM, [x * 1.01, 0, 0, 0, 0, 0]).within_limits[0] == np.False_


def test_cartesian_limits_derivation():
    """x and pitch from Table I; y, z, roll, yaw are the pitch fraction (10 deg
    over the pitch reach) of each axis's reach, rounded down (docs/assumptions.md)."""
    lim = GEOM.limits.cartesian
    assert lim["x"] == 0.45 and lim["pitch"] == pytest.approx(math.radians(10))
    reach = {ax: min(reach_along(GEOM, k, 1), reach_along(GEOM, k, -1)) for k, ax in enumerate(AXES)}
    frac = math.radians(10) / reach["pitch"]
    for ax, step in (("y", 0.01), ("z", 0.01)):
        assert lim[ax] == pytest.approx(math.floor(reach[ax] * frac / step) * step, abs=1e-9)
    for ax in ("roll", "yaw"):
        deg = math.degrees(reach[ax] * frac)
        assert math.degrees(lim[ax]) == pytest.approx(math.floor(deg), abs=1e-9)


def test_geometry_validation():
    with pytest.raises(ValueError, match="base_joints"):
        default_geometry().__class__(np.zeros((5, 3)), GEOM.platform_joints, 0.7)
    with pytest.raises(ValueError, match="platform_joints"):
        default_geometry().__class__(GEOM.base_joints, np.full((6, 3), np.nan), 0.7)
    with pytest.raises(ValueError, match="leg_length_max"):
        PlatformLimits(leg_length_max=0.4)
    with pytest.raises(ValueError, match="base_radius"):
        symmetric_hexapod(-1, 0.5, 0.3, 0.3)
    with pytest.raises(ValueError, match="poses"):
        inverse_kinematics(GEOM, np.zeros((3, 5)))
